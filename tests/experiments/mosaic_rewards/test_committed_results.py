"""The committed ``docs/results/mosaic_rewards*`` files are what their CSVs give.

docs/mosaic.md includes ``table.md``, ``conclusions.md`` and ``replication_claims.md``; this
regenerates them (and the tests) from the committed ``metrics.csv`` files and fails when they
disagree, so the docs say only what the data show.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from prefenvs.experiments.config import load_config
from prefenvs.experiments.mosaic_rewards import MosaicRewardsConfig, paired_tests
from prefenvs.experiments.mosaic_rewards.report import (
    conclusions,
    mosaic_rewards_table,
    read_metrics,
    read_tests,
)

ROOT = Path(__file__).resolve().parents[3]
RESULTS = [(ROOT / "docs" / "results" / name, ROOT / "configs" / f"{name}.yaml")
           for name in ("mosaic_rewards", "mosaic_rewards_reasons", "mosaic_rewards_noisy")]


@pytest.mark.parametrize(("folder", "config_path"), RESULTS, ids=lambda p: Path(p).name)
def test_tables_are_generated_from_the_csvs(folder, config_path):
    config = load_config(config_path, MosaicRewardsConfig)
    rows = read_metrics(folder / "metrics.csv")
    assert {r["seed"] for r in rows} == set(config.seeds)
    tests = paired_tests(rows, config.alpha, config.effect_of_interest, config.family)
    committed = read_tests(folder / "tests.csv")
    assert len(tests) == len(committed)
    for new, old in zip(tests, committed, strict=True):
        assert new["verdict"] == old["verdict"]
        for key in ("mean_diff", "ci_low", "ci_high", "p_holm"):
            assert (math.isnan(new[key]) and math.isnan(old[key])) or new[key] == pytest.approx(
                old[key], rel=1e-6, abs=1e-9)
    metric = config.family[0]
    assert (folder / "table.md").read_text() == mosaic_rewards_table(rows, committed,
                                                                     metric) + "\n"
    assert (folder / "conclusions.md").read_text() == "\n".join(
        conclusions(committed, metric)) + "\n"


@pytest.mark.parametrize("name", ["mosaic_rewards", "mosaic_rewards_rep20"])
def test_replication_claims_are_the_held_out_runs(name):
    """Both replications check the one primary (``mosaic_rewards``'s tests)."""
    from prefenvs.experiments.claims import check_claims
    from prefenvs.experiments.mosaic_rewards.report import TEST_KEYS

    folder = ROOT / "docs" / "results" / name
    claims = check_claims(read_tests(RESULTS[0][0] / "tests.csv"),
                          read_tests(folder / "replication" / "tests.csv"), TEST_KEYS)
    text = (folder / "replication_claims.csv").read_text().splitlines()
    assert len(text) == len(claims) + 1
    statuses = [line.rsplit(",", 1)[1] for line in text[1:]]
    assert statuses == [c["status"] for c in claims]
