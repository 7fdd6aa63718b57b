"""Benchmark: ``labels import`` of a large labels file, against the pure-jsonschema check.

Run: ``taskset -c 1 python bench/label_import.py [--lines 100000] [--baseline-lines 2000]
[--csv bench/results/label_import.csv]``.

Lines: rating, comparison and choice answers in turn, each of its own query (small arrays, about
590 bytes a line; 100,000 lines are 59 MB, under the 60 MiB import limit). Both paths import
into a new store in this process: the import as shipped (jsonschema-rs decides each line,
jsonschema words only a refusal) on ``--lines`` lines, and the same import with jsonschema
deciding every line (as before issue 38) on ``--baseline-lines`` lines (it is 100 times
slower per line). Prints and writes wall and CPU seconds, lines/s, the peak resident memory
of the process, and the speed-up in lines/s. The issue's probe measured 170 lines/s for the
import before (2,000 lines in 11.8 s, with the quadratic conflict check as well).
"""

from __future__ import annotations

import argparse
import csv
import resource
import tempfile
import time
from pathlib import Path

import numpy as np


def write_lines(path: Path, n: int) -> None:
    """``n`` lines of one teacher, each answering a query of its own."""
    from oracles import (
        Choice,
        ChoiceAnswer,
        Comparison,
        ComparisonAnswer,
        Option,
        Rating,
        RatingAnswer,
    )
    from oracles.labels.jsonl import LabelRecord

    rng = np.random.default_rng(0)
    with path.open("w", encoding="utf-8") as f:
        for i in range(n):
            if i % 3 == 0:
                q, a = Rating(rng.normal(size=(5, 4)), context={"i": i}), RatingAnswer(1 + i % 5)
            elif i % 3 == 1:
                q = Comparison(rng.normal(size=(3, 3)), rng.normal(size=(3, 3)), context={"i": i})
                a = ComparisonAnswer((0.0, 0.5, 1.0)[i % 3])
            else:
                q = Choice(tuple(Option(rng.normal(size=(2, 2)), rng.random(3)) for _ in range(2)))
                a = ChoiceAnswer(i % 2)
            f.write(LabelRecord(i, "human:alice", 1.7e9 + i, q, a).to_line() + "\n")


def timed_import(path: Path, out: Path, *, reference_only: bool) -> dict:
    from oracles.labels import schema
    from oracles.labels.jsonl import import_labels

    if reference_only:
        schema._rs_validator.cache_clear()
        real, schema._rs_validator = schema._rs_validator, lambda: None
    try:
        wall, cpu = time.perf_counter(), time.process_time()
        imported, _ = import_labels(path, out)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    finally:
        if reference_only:
            schema._rs_validator = real
    return {"path": "jsonschema only (before)" if reference_only else "as shipped",
            "lines": imported, "MB": round(path.stat().st_size / 1e6, 1),
            "wall_s": round(wall, 2), "cpu_s": round(cpu, 2),
            "lines_per_s": round(imported / wall), "lines_per_cpu_s": round(imported / cpu),
            "peak_rss_MB": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--lines", type=int, default=100_000)
    parser.add_argument("--baseline-lines", type=int, default=2_000)
    parser.add_argument("--csv", type=Path, default=None)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="label-import-bench-") as tmp:
        tmp = Path(tmp)
        small, big = tmp / "small.jsonl", tmp / "big.jsonl"
        write_lines(small, args.baseline_lines)
        write_lines(big, args.lines)
        rows = [timed_import(small, tmp / "before.sqlite", reference_only=True),
                timed_import(small, tmp / "small.sqlite", reference_only=False),
                timed_import(big, tmp / "big.sqlite", reference_only=False)]
    base = rows[0]["lines_per_cpu_s"]
    for r in rows:
        r["speedup"] = round(r["lines_per_cpu_s"] / base, 1)
    fields = list(rows[0])
    print(" | ".join(fields))
    for r in rows:
        print(" | ".join(str(r[f]) for f in fields))
    if args.csv is not None:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        with args.csv.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=fields)
            writer.writeheader()
            writer.writerows(rows)


if __name__ == "__main__":
    main()
