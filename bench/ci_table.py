#!/usr/bin/env python
"""A markdown table of means and 95 % t-intervals over seeds, from a committed results CSV.

    python bench/ci_table.py CSV --group condition --values accuracy spearman
    python bench/ci_table.py CSV --group condition --pivot objective --value value --last timestep

``--values``: one column per named value column (wide CSVs such as
``bench/results/pebble_reward_epochs.csv``). ``--pivot COL --value V``: one column per distinct
entry of COL, of value V (long CSVs such as an experiment's ``metrics.csv``); ``--last T`` keeps
only the rows at the largest T of each group and seed (the final evaluation).
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import numpy as np

from prefenvs.experiments.stats import mean_ci


def table(rows: list[dict[str, str]], group: str, columns: dict[str, list[tuple[str, str]]]
          ) -> str:
    """Markdown rows: ``columns`` maps a header to (column filter, value column) pairs."""
    groups = list(dict.fromkeys(r[group] for r in rows))
    lines = [f"| {group} | n | " + " | ".join(columns) + " |",
             "|---" * (len(columns) + 2) + "|"]
    for g in groups:
        cells, n = [], 0
        for _, (match, value) in columns.items():
            x = np.array([float(r[value]) for r in rows if r[group] == g and match(r)])
            mean, half = mean_ci(x)
            n = max(n, len(x))
            cells.append(f"{float(mean):.3f} ± {float(half):.3f}")
        lines.append(f"| {g} | {n} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("csv", type=Path)
    p.add_argument("--group", default="condition")
    p.add_argument("--values", nargs="+", default=[])
    p.add_argument("--pivot")
    p.add_argument("--value", default="value")
    p.add_argument("--last")
    args = p.parse_args()
    with args.csv.open() as f:
        rows = list(csv.DictReader(f))
    if args.last:
        last: dict[tuple, float] = defaultdict(lambda: -np.inf)
        for r in rows:
            key = (r[args.group], r.get("seed"))
            last[key] = max(last[key], float(r[args.last]))
        rows = [r for r in rows if float(r[args.last]) == last[(r[args.group], r.get("seed"))]]
    if args.pivot:
        names = list(dict.fromkeys(r[args.pivot] for r in rows))
        columns = {n: ((lambda r, n=n: r[args.pivot] == n), args.value) for n in names}
    else:
        columns = {v: ((lambda r: True), v) for v in args.values}
    print(table(rows, args.group, columns))


if __name__ == "__main__":
    main()
