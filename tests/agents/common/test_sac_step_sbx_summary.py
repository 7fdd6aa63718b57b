"""The sbx comparison's summary (docs/pebble.md's FastSAC/sbx ratios) comes from its per-turn CSV.

The medians and quartiles are checked against numpy's (the Weibull plotting position is the
exclusive method of ``statistics.quantiles``), and the committed summary must be what the
committed per-turn CSV gives.
"""

import csv
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]
RAW = ROOT / "bench" / "results" / "sac_step_sbx.csv"
SUMMARY = ROOT / "bench" / "results" / "sac_step_sbx_summary.csv"


@pytest.fixture
def bench(load_script):
    return load_script("bench/sac_step_sbx.py")


def _rows(path: Path) -> list[dict]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_ratios_pair_turns_of_one_repeat_and_match_numpy(bench):
    rng = np.random.default_rng(3)
    speed = {p: rng.uniform(5, 20, 9) for p in ("sb3", "fast", "sbx")}
    rows = [{"task": "T", "networks": "8x8", "batch": 4, "path": p, "repeat": k,
             "steps_per_s": speed[p][k]} for k in range(9) for p in speed]
    summary = bench.summarize([rows[i] for i in rng.permutation(len(rows))])  # any row order
    assert [(r["path"], r["against"]) for r in summary] == list(bench.PAIRS)
    for row in summary:
        ratio = speed[row["path"]] / speed[row["against"]]
        q1, q3 = np.percentile(ratio, [25, 75], method="weibull")
        assert row["median_ratio"] == pytest.approx(np.median(ratio))
        assert (row["ratio_q1"], row["ratio_q3"]) == pytest.approx((q1, q3))
        assert row["turns"] == 9


def test_the_committed_summary_is_what_the_per_turn_csv_gives(bench):
    committed = _rows(SUMMARY)
    remade = bench.summarize(_rows(RAW))
    assert [(r["task"], r["path"], r["against"]) for r in committed] == \
        [(r["task"], r["path"], r["against"]) for r in remade]
    for old, new in zip(committed, remade, strict=True):
        for key in ("median_ratio", "ratio_q1", "ratio_q3"):
            assert float(old[key]) == pytest.approx(new[key], rel=1e-12), (old, key)
