"""The committed parser-accuracy table (docs/mosaic.md) is what the parser gives today.

Accuracy is deterministic, so a change of the parser or its lexicons that moves any field
fails here until ``python bench/mosaic_parser.py --csv bench/results/mosaic_parser.csv`` is
re-run; the milliseconds per sentence are timings and are not compared.
"""

import csv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
TABLE = ROOT / "bench" / "results" / "mosaic_parser.csv"


def test_the_committed_accuracies_are_the_parsers(load_script):
    bench = load_script("bench/mosaic_parser.py")
    with TABLE.open(newline="") as fh:
        committed = list(csv.DictReader(fh))
    measured = bench.measure()
    assert [(r["case"], r["parser"]) for r in committed] == \
        [(r["case"], r["parser"]) for r in measured]
    for old, new in zip(committed, measured, strict=True):
        assert int(old["sentences"]) == new["sentences"]
        for field in bench.FIELDS:
            assert float(old[field]) == pytest.approx(new[field], abs=1e-12), (old, field)
