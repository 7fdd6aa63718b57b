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
RAW = ROOT / "bench" / "results" / "pebble_labels.csv"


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


@pytest.mark.skipif(not RAW.exists(), reason="the bench's results are not committed")
def test_committed_tables_are_the_raw_csvs(tmp_path, bench):
    copy = tmp_path / RAW.name
    copy.write_text(RAW.read_text())
    for made in bench.write_tables(copy):
        assert made.read_text() == (RAW.parent / made.name).read_text(), made.name
