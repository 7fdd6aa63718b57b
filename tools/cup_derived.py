"""Cup-and-ball values the docs quote that no committed file holds as such: writes or checks CSVs.

- ``docs/results/cup_start.csv``: the recorded start's record, read from
  ``prefenvs/assets/cup_and_ball_start.npz`` (written by ``tools/find_cup_start.py``): its ray,
  scale (50-D norm from the catch, rad), cost (the miss, in m and in cup radii of the bundled
  model), robustness (hit rate of 100 perturbations of the catch at ``robust_sigma``), the
  exploration it records, and its search log, one line a row.
- ``docs/results/cup_vs_paper.csv``: the Student-t 95 % CIs of the paper's means, from the
  means, SDs and numbers of ``docs/results/paper_values.csv`` (Study 2: 30 runs per condition;
  Study 1: 30 participants between two conditions, read as 15 each, which the paper does not
  state), and Study 1's first hit and hit ratio over its first 15 runs per condition (the 15
  lowest seeds, the paper's Study 1 size; ``docs/results/cup_study1/metrics.csv``) with the
  rank-sum p (:func:`prefenvs.experiments.stats.rank_sum_test`, as the studies' summaries).

Nothing here is measured anew: both files follow from committed data, so the docs' numbers have
a file behind them that a change of the start, the study or the paper's values regenerates.

Usage::

    python tools/cup_derived.py            # write both CSVs
    python tools/cup_derived.py --check    # exit 1 if a file is not what the data gives
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
START_OUT = RESULTS / "cup_start.csv"
PAPER_OUT = RESULTS / "cup_vs_paper.csv"
PAPER_VALUES = RESULTS / "paper_values.csv"
STUDY1 = RESULTS / "cup_study1"
PAPER_SIZE = 15
"""Runs per condition at the paper's Study 1 size (its 30 participants over two conditions)."""
PAPER_FIELDS = ["source", "study", "metric", "condition", "n", "mean", "sd", "ci_low",
                "ci_high", "rank_sum_p"]
CONDITIONS = {"absolute scale": "absolute", "preference-based": "preference"}
"""The paper's condition names (``paper_values.csv``' quantities) and the studies' names."""


def _render(fields: list[str], rows: list[dict[str, Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=fields, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def start_rows() -> list[dict[str, Any]]:
    """The recorded start's scalars and search log, as ``field, value`` rows."""
    from prefenvs.envs.cup_and_ball import CupGeometry, load_start

    start = load_start()
    cost = float(start["cost0"])
    rows = [{"field": "ray", "value": int(start["ray"])},
            {"field": "scale_rad", "value": round(float(start["scale"]), 6)},
            {"field": "cost_m", "value": round(cost, 6)},
            {"field": "cost_cup_radii", "value": round(cost / CupGeometry().cup_radius, 6)},
            {"field": "robustness", "value": float(start["robustness"])},
            {"field": "robust_sigma_rad", "value": float(start["robust_sigma"])},
            {"field": "sigma0_rad", "value": float(start["sigma0"])},
            {"field": "decay_on", "value": str(start["decay_on"])}]
    rows += [{"field": "log", "value": str(line)} for line in start["log"]]
    return rows


def _paper(study: str, quantity: str) -> float:
    """One value of ``paper_values.csv`` (the cup-and-ball paper's), by study and quantity."""
    with PAPER_VALUES.open(newline="", encoding="utf-8") as fh:
        found = [r["value"] for r in csv.DictReader(fh) if r["paper"].startswith("001 ")
                 and r["where"].startswith(study) and r["quantity"] == quantity]
    if len(found) != 1:
        raise ValueError(f"{PAPER_VALUES.name}: {len(found)} rows for {study!r}, {quantity!r}")
    return float(found[0])


def _row(source: str, study: str, metric: str, condition: str, n: int, mean: float,
         sd: float, p: float | str = "") -> dict[str, Any]:
    from scipy import stats

    half = stats.t.ppf(0.975, n - 1) * sd / np.sqrt(n)
    return {"source": source, "study": study, "metric": metric, "condition": condition, "n": n,
            "mean": round(mean, 6), "sd": round(sd, 6), "ci_low": round(mean - half, 6),
            "ci_high": round(mean + half, 6),
            "rank_sum_p": p if p == "" else float(f"{p:.6g}")}


def paper_rows() -> list[dict[str, Any]]:
    """The paper's CIs, then Study 1's first ``PAPER_SIZE`` runs per condition."""
    import yaml

    from prefenvs.experiments.stats import rank_sum_test

    out = []
    sizes = {"Study 2": int(_paper("Study 2", "optimization runs per condition")),
             "Study 1": int(_paper("Study 1", "participants, both conditions (between-subject)"))
             // len(CONDITIONS)}
    for study in ("Study 2", "Study 1"):
        for metric in ("first hit", "hit ratio"):
            for paper_name, name in CONDITIONS.items():
                mean = _paper(study, f"{metric}, {paper_name} (M)")
                sd = _paper(study, f"{metric}, {paper_name} (SD)")
                out.append(_row("paper", study, metric, name, sizes[study], mean, sd))
    budget = yaml.safe_load((STUDY1 / "config.yaml").read_text())["max_rollouts"]
    with (STUDY1 / "metrics.csv").open(newline="", encoding="utf-8") as fh:
        runs = list(csv.DictReader(fh))
    for metric, key in (("first hit", "first_hit"), ("hit ratio", "hit_ratio")):
        values = {}
        for name in CONDITIONS.values():
            rows = sorted((r for r in runs if r["condition"] == name),
                          key=lambda r: int(r["seed"]))[:PAPER_SIZE]
            values[name] = np.array([budget if key == "first_hit" and r[key] in ("", "None")
                                     else float(r[key]) for r in rows])
        p = rank_sum_test(values["absolute"], values["preference"])[2]
        for name, v in values.items():
            out.append(_row(f"cup_study1, first {PAPER_SIZE} runs", "Study 1", metric, name,
                            v.size, float(v.mean()), float(v.std(ddof=1)), p))
    return out


def outputs() -> dict[Path, str]:
    """Each CSV's path and its text as the committed data gives it."""
    return {START_OUT: _render(["field", "value"], start_rows()),
            PAPER_OUT: _render(PAPER_FIELDS, paper_rows())}


def main(argv: list[str] | None = None) -> int:
    """Write the CSVs, or with ``--check`` compare them; the exit status (1: one differs)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="exit 1 if a committed file differs from what the data gives")
    args = parser.parse_args(argv)
    status = 0
    for path, text in outputs().items():
        if args.check:
            if not path.is_file() or path.read_text(encoding="utf-8") != text:
                print(f"{path} is not what the committed data gives: run "
                      "python tools/cup_derived.py", file=sys.stderr)
                status = 1
        else:
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path.relative_to(ROOT)} ({len(text.splitlines()) - 1} rows)")
    return status


if __name__ == "__main__":
    raise SystemExit(main())
