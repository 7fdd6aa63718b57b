"""Mean learning curves of a tier-2 run, normalized by SAC's final w·R: where each levels off.

A run's ``curves.csv`` holds every evaluation of every seed. :func:`mean_curves` gives, per
condition (SAC on w·r included) and evaluation step, the seeds' mean w·R with its 95 % t
interval and the normalized mean (mean − random) / (SAC's final mean − random), so one table
shows when SAC reaches its plateau and whether a learner still rises after its last feedback
round. Descriptive: no test is made on it.

Run ``python -m prefenvs.experiments.mosaic.policies.curves RUN OUT.csv``.
"""

from __future__ import annotations

import argparse
import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from prefenvs.experiments.mosaic.policies.report import RANDOM, sac_curve
from prefenvs.experiments.runs import write_csv
from prefenvs.experiments.stats import summarize

__all__ = ["CURVE_FIELDS", "mean_curves", "normalized_by_step"]

CURVE_FIELDS = ["task", "condition", "timestep", "n", "weighted_total", "ci_low", "ci_high",
                "normalized"]
"""Columns of the mean-curve table: ``weighted_total`` the seeds' mean w·R at ``timestep``
with its 95 % t interval, ``normalized`` that mean as a share of SAC's final gain over
random actions (1 = SAC at the run's last evaluation)."""


def mean_curves(curves: Sequence[Mapping[str, Any]], task: str) -> list[dict[str, Any]]:
    """The mean-curve rows (:data:`CURVE_FIELDS`) of ``task``, conditions in first-seen order.

    Args:
        curves: ``curves.csv`` rows (``task``, ``condition``, ``seed``, ``timestep``,
            ``objective``, ``value``); the ``weighted_total`` objective is used.
        task: the env id.

    Raises:
        ValueError: if the rows hold no SAC and random-action curves of ``task``.
    """
    reference = sac_curve(curves, task)
    if reference is None:
        raise ValueError(f"curves hold no SAC and random-action rows of task {task!r}")
    low, top = reference["random"], reference["final"]
    values: dict[tuple[str, int], list[float]] = {}
    for r in curves:
        if r["task"] == task and r["objective"] == "weighted_total" and r["condition"] != RANDOM:
            values.setdefault((r["condition"], int(r["timestep"])), []).append(float(r["value"]))
    out = []
    for (condition, step), vs in values.items():
        n, mean, _, ci_low, ci_high = summarize(vs)
        out.append({"task": task, "condition": condition, "timestep": step, "n": n,
                    "weighted_total": mean, "ci_low": ci_low, "ci_high": ci_high,
                    "normalized": (mean - low) / (top - low)})
    return out


def normalized_by_step(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """:func:`mean_curves` rows side by side, one row per (task, timestep).

    Each condition's normalized mean is a column named after it (empty where it was not
    evaluated at that step).
    """
    conditions = list(dict.fromkeys(r["condition"] for r in rows))
    table: dict[tuple[str, int], dict[str, Any]] = {}
    for r in rows:
        line = table.setdefault((r["task"], int(r["timestep"])),
                                {"task": r["task"], "timestep": int(r["timestep"]),
                                 **dict.fromkeys(conditions, "")})
        line[r["condition"]] = r["normalized"]
    return [table[k] for k in sorted(table)]


def main(argv: Sequence[str] | None = None) -> None:
    """``RUN OUT.csv``: the mean curves of every task of a run folder.

    Beside ``OUT.csv`` it writes ``OUT_by_step.csv``, the normalized means side by side
    (:func:`normalized_by_step`).
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="a mosaic_policies run folder")
    parser.add_argument("out", type=Path, help="the table to write (CSV)")
    args = parser.parse_args(argv)
    with (args.run / "curves.csv").open(newline="") as fh:
        curves = list(csv.DictReader(fh))
    rows = [row for task in dict.fromkeys(r["task"] for r in curves)
            for row in mean_curves(curves, task)]
    write_csv(args.out, rows, CURVE_FIELDS)
    write_csv(args.out.with_name(args.out.stem + "_by_step.csv"), normalized_by_step(rows))


if __name__ == "__main__":
    main()
