"""The PEBBLE-vs-imitation label-efficiency bench: its summary and tests come from its raw CSV.

The paired test is checked against an independent computation; the committed tables (when the
bench's CSV is committed) must be what the raw CSV gives.
"""

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

ROOT = Path(__file__).resolve().parents[3]
RAWS = sorted((ROOT / "bench" / "results").glob("pebble_labels*.csv"))
RAWS = [p for p in RAWS if not p.stem.endswith(("_summary", "_tests"))]


@pytest.fixture
def bench(load_script):
    return load_script("bench/pebble_labels.py")


def _write(path, rows, fields):
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)


def test_summary_and_paired_tests_of_a_small_raw_csv(tmp_path, bench):
    rng = np.random.default_rng(0)
    pebble, imit = rng.uniform(0.6, 1.0, 5), rng.uniform(0.2, 0.6, 5)
    rows = [{"method": "SAC (true reward)", "budget": 0, "seed": s, "labels": 0, "return": 1,
             "normalized": 1.0, "random_return": 0, "ceiling_return": 1, "seconds": 1}
            for s in range(5)]
    for name, values in (("PEBBLE", pebble), ("imitation PreferenceComparisons", imit)):
        rows += [{"method": name, "budget": 50, "seed": s, "labels": 50, "return": v,
                  "normalized": v, "random_return": 0, "ceiling_return": 1, "seconds": 2}
                 for s, v in enumerate(values)]
    rows += [{"method": "PEBBLE", "budget": 200, "seed": s, "labels": 200, "return": 1,
              "normalized": 1.0, "random_return": 0, "ceiling_return": 1, "seconds": 2}
             for s in range(2)]  # two seeds only: no interval
    _write(tmp_path / "raw.csv", rows, bench.RUN_FIELDS)
    summary, tests = bench.write_tables(tmp_path / "raw.csv")
    with summary.open() as fh:
        got = {(r["method"], r["budget"]): r for r in csv.DictReader(fh)}
    half = stats.t.ppf(0.975, 4) * pebble.std(ddof=1) / math.sqrt(5)
    assert got[("PEBBLE", "50")]["95 % CI"] == (f"[{pebble.mean() - half:.3f}, "
                                                f"{pebble.mean() + half:.3f}]")
    assert got[("PEBBLE", "200")]["95 % CI"] == "n < 3"
    with tests.open() as fh:
        (row,) = list(csv.DictReader(fh))  # budget 200 has no imitation runs
    d = pebble - imit
    assert float(row["mean_diff"]) == pytest.approx(d.mean(), abs=1e-4)
    assert float(row["p"]) == pytest.approx(stats.ttest_rel(pebble, imit).pvalue, abs=1e-4)
    assert row["verdict"] == "better"


@pytest.mark.parametrize("raw", RAWS, ids=[p.stem for p in RAWS])
def test_committed_tables_are_the_raw_csvs(tmp_path, bench, raw):
    copy = tmp_path / raw.name
    copy.write_text(raw.read_text())
    for made in bench.write_tables(copy):
        assert made.read_text() == (raw.parent / made.name).read_text(), made.name


def test_the_docs_reading_of_the_100_label_anchor_is_its_csv():
    """docs/pebble.md: at 100 labels PEBBLE is ahead of imitation, with the per-seed counts."""
    raw = ROOT / "bench" / "results" / "pebble_labels_b100.csv"
    with raw.open() as fh:
        rows = list(csv.DictReader(fh))
    norm = {m: [float(r["normalized"]) for r in rows if r["method"] == m]
            for m in ("PEBBLE", "imitation PreferenceComparisons")}
    assert sum(v >= 0.96 for v in norm["PEBBLE"]) == 7
    imitation = norm["imitation PreferenceComparisons"]
    assert sum(v >= 0.96 for v in imitation) == 2 and sum(v <= 0.05 for v in imitation) == 5
    with (raw.parent / "pebble_labels_b100_tests.csv").open() as fh:
        (test,) = list(csv.DictReader(fh))
    assert test["verdict"] == "better"
    page = " ".join((ROOT / "docs" / "pebble.md").read_text().split())
    assert f"p = {float(test['p']):.4f} (one test)" in page
