"""How far a re-run of one tier-2 config under changed code moved its runs and its contrasts.

A re-run of the same config (same seeds, settings and package versions) under code that
changed one thing, e.g. the label store's per-session answer reuse (schema version 3), gives
the same runs wherever the change does not reach and other ones where it does. Given the
``metrics.csv`` rows of both, :func:`rerun_shift` says per (task, condition) how many runs
changed and by how much (after minus before, paired by seed, with its 95 % t interval), and
per contrast what the paired difference was before and after. It is descriptive: the seeds
are the earlier run's own, and nothing is claimed on them.

Run ``python -m prefenvs.experiments.mosaic.policies.rerun BEFORE AFTER OUT.csv [--seeds
508-523]`` on two run folders (the contrasts are those of AFTER's ``config.yaml``; ``--seeds``
keeps only those seeds, e.g. the ones a premise check trained again).
"""

from __future__ import annotations

import argparse
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

from prefenvs.experiments.stats import summarize

__all__ = ["SHIFT_FIELDS", "rerun_shift", "write_rerun_shift"]

SHIFT_FIELDS = ["task", "row", "n", "changed", "before", "after", "shift", "shift_low",
                "shift_high", "max_abs_shift"]
"""Columns of the shift table. ``row`` is a condition (``before`` / ``after``: its mean
normalized return; ``shift``: the mean of after minus before per seed) or a contrast
``A - B`` (``before`` / ``after``: the mean paired difference A - B in each run; ``shift``:
after minus before of that difference). ``changed`` counts the seeds whose value moved by more
than 1e-12; ``shift_low`` / ``shift_high`` is the 95 % t interval of the shift."""

_TOLERANCE = 1e-12


def _by_seed(rows: Sequence[Mapping[str, Any]], metric: str, keep: Collection[int] | None
             ) -> dict[tuple[str, str], dict[int, float]]:
    out: dict[tuple[str, str], dict[int, float]] = {}
    for r in rows:
        if keep is not None and int(r["seed"]) not in keep:
            continue
        out.setdefault((r["task"], r["condition"]), {})[int(r["seed"])] = float(r[metric])
    return out


def _row(task: str, name: str, before: Sequence[float], after: Sequence[float]
         ) -> dict[str, Any]:
    shifts = [a - b for a, b in zip(after, before, strict=True)]
    n, mean, _, low, high = summarize(shifts)
    return {"task": task, "row": name, "n": n,
            "changed": sum(abs(s) > _TOLERANCE for s in shifts),
            "before": sum(before) / n, "after": sum(after) / n, "shift": mean,
            "shift_low": low, "shift_high": high,
            "max_abs_shift": max(abs(s) for s in shifts)}


def rerun_shift(before: Sequence[Mapping[str, Any]], after: Sequence[Mapping[str, Any]],
                contrasts: Sequence[Sequence[str]], metric: str = "normalized_return",
                seeds: Collection[int] | None = None) -> list[dict[str, Any]]:
    """The shift table (:data:`SHIFT_FIELDS`) of a re-run, over the seeds both runs have.

    Args:
        before: ``metrics.csv`` rows of the earlier run (``task``, ``condition``, ``seed``,
            ``metric``).
        after: the same of the re-run.
        contrasts: ``[condition, baseline]`` pairs, as the config's ``contrasts``.
        metric: the column compared.
        seeds: only these seeds (None: every seed both runs have).

    Raises:
        ValueError: if the runs share no (task, condition, seed).
    """
    old, new = _by_seed(before, metric, seeds), _by_seed(after, metric, seeds)
    out: list[dict[str, Any]] = []
    for key in (k for k in old if k in new):
        shared = sorted(set(old[key]) & set(new[key]))
        if shared:
            out.append(_row(key[0], key[1], [old[key][s] for s in shared],
                            [new[key][s] for s in shared]))
    if not out:
        raise ValueError("the two runs share no (task, condition, seed)"
                         + (" among the seeds asked" if seeds is not None else "")
                         + ": nothing to compare")
    for task in dict.fromkeys(r["task"] for r in out):
        for condition, baseline in contrasts:
            a, b = (task, condition), (task, baseline)
            if not all(k in old and k in new for k in (a, b)):
                continue
            shared = sorted(set(old[a]) & set(old[b]) & set(new[a]) & set(new[b]))
            if shared:
                out.append(_row(task, f"{condition} - {baseline}",
                                [old[a][s] - old[b][s] for s in shared],
                                [new[a][s] - new[b][s] for s in shared]))
    return out


def write_rerun_shift(before: Path, after: Path, out: Path, contrasts: Sequence[Sequence[str]],
                      seeds: Collection[int] | None = None) -> list[dict[str, Any]]:
    """Read two ``metrics.csv`` files, write their shift table to ``out`` and return it."""
    from prefenvs.experiments.runs import read_csv_typed, write_csv

    text = {"task", "condition"}
    rows = rerun_shift(read_csv_typed(before, set(), text), read_csv_typed(after, set(), text),
                       contrasts, seeds=seeds)
    write_csv(out, rows, SHIFT_FIELDS)
    return rows


def main(argv: Sequence[str] | None = None) -> None:
    """``BEFORE AFTER OUT.csv``: two run folders' shift table under AFTER's contrasts."""
    from prefenvs.experiments.registry import load_experiment_config

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path, help="the earlier run folder")
    parser.add_argument("after", type=Path, help="the re-run's folder")
    parser.add_argument("out", type=Path, help="the shift table to write (CSV)")
    parser.add_argument("--seeds", help="only these seeds: FIRST-LAST (inclusive)")
    args = parser.parse_args(argv)
    seeds = None
    if args.seeds is not None:
        first, _, last = args.seeds.partition("-")
        if not (first.isdigit() and last.isdigit() and int(first) <= int(last)):
            parser.error(f"--seeds {args.seeds!r}: expected FIRST-LAST, e.g. 508-523")
        seeds = range(int(first), int(last) + 1)
    _, config = load_experiment_config(args.after / "config.yaml")
    write_rerun_shift(args.before / "metrics.csv", args.after / "metrics.csv", args.out,
                      config.contrasts, seeds)


if __name__ == "__main__":
    main()
