"""The committed policy-level μ-inheritance ablation: its table regenerates from metrics.csv,
and the paired difference behind docs/learners.md's "not told apart" is the CSV's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from prefenvs.experiments.mosaic import MosaicAblationConfig, ablation_table
from prefenvs.experiments.runs import read_csv_typed
from prefenvs.experiments.stats import paired_difference

RUN = Path(__file__).resolve().parents[3] / "docs" / "results" / "mosaic_inheritance"


def _rows():
    return read_csv_typed(RUN / "metrics.csv", ints={"seed", "timestep", "labels"},
                          text={"task", "condition", "objective"})


def test_the_committed_table_is_the_metrics():
    config = MosaicAblationConfig.model_validate(yaml.safe_load((RUN / "config.yaml").read_text()))
    assert (RUN / "table.md").read_text() == ablation_table(_rows(), config)


def test_inheritance_is_not_told_apart_at_the_policy_level():
    final = {}
    for r in _rows():
        if r["timestep"] == 3000 and r["objective"] == "weighted_total":
            final.setdefault(r["condition"], {})[r["seed"]] = r["value"]
    on, off = final["weighted_mosaic"], final["weighted_mosaic_no_inheritance"]
    assert sorted(on) == sorted(off) == list(range(8))
    row = paired_difference([on[s] - off[s] for s in sorted(on)], bound=50.0)
    assert row["ci_low"] < 0 < row["ci_high"] and row["p"] > 0.05
    assert row["mean_diff"] == pytest.approx(-30.5, abs=0.05)
    assert np.isfinite(row["p_tost"])
