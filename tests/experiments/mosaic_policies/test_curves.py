"""mean_curves: the seeds' mean w·R per step, normalized by SAC's final gain over random."""

import numpy as np
import pytest
from scipy import stats

from prefenvs.experiments.mosaic.policies.curves import mean_curves, normalized_by_step


def _curves():
    rows = []
    sac = {1000: [-300.0, -280.0, -320.0], 2000: [-50.0, -40.0, -60.0]}
    pref = {1000: [-350.0, -330.0, -340.0], 2000: [-150.0, -100.0, -125.0]}
    for condition, table in (("sac", sac), ("preference", pref)):
        for step, values in table.items():
            for seed, v in enumerate(values):
                rows.append({"task": "T", "condition": condition, "seed": seed,
                             "timestep": step, "objective": "weighted_total", "value": v})
                rows.append({"task": "T", "condition": condition, "seed": seed,
                             "timestep": step, "objective": "total", "value": 9e9})
    for seed, v in enumerate([-450.0, -440.0, -460.0]):
        rows.append({"task": "T", "condition": "random", "seed": seed, "timestep": 2000,
                     "objective": "weighted_total", "value": v})
    return rows


def test_means_intervals_and_normalization_against_a_hand_computation():
    rows = {(r["condition"], r["timestep"]): r for r in mean_curves(_curves(), "T")}
    assert set(rows) == {("sac", 1000), ("sac", 2000), ("preference", 1000),
                         ("preference", 2000)}  # random is the reference, not a curve
    pref = np.array([-150.0, -100.0, -125.0])
    half = stats.t.ppf(0.975, 2) * pref.std(ddof=1) / np.sqrt(3)
    row = rows[("preference", 2000)]
    assert row["weighted_total"] == pytest.approx(-125.0)
    assert (row["ci_low"], row["ci_high"]) == pytest.approx((-125.0 - half, -125.0 + half))
    assert row["normalized"] == pytest.approx((-125.0 + 450.0) / (-50.0 + 450.0))
    assert rows[("sac", 2000)]["normalized"] == pytest.approx(1.0)
    wide = normalized_by_step(list(rows.values()))
    assert [(w["timestep"], w["sac"]) for w in wide] == [
        (1000, pytest.approx(150.0 / 400.0)), (2000, pytest.approx(1.0))]


def test_a_task_without_a_reference_is_named():
    with pytest.raises(ValueError, match="no SAC and random-action rows of task 'U'"):
        mean_curves(_curves(), "U")
