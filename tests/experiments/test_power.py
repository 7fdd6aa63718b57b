"""The power analysis against Cohen's (1988) table and a simulation."""

import csv

import numpy as np
import pytest

from prefenvs.experiments.power import pilot_power, seeds_for_difference, t_test_power


@pytest.mark.parametrize(("effect", "n"), [(0.5, 64), (0.8, 26), (1.0, 17)])
def test_two_group_seeds_match_cohens_table(effect, n):
    assert seeds_for_difference(effect * 0.2, 0.2) == n


def test_power_matches_a_simulation_of_the_t_test():
    from scipy import stats

    rng = np.random.default_rng(0)
    a = rng.normal(0.0, 1.0, size=(4000, 10))
    b = rng.normal(0.9, 1.0, size=(4000, 10))
    found = (stats.ttest_ind(a, b, axis=1).pvalue < 0.05).mean()
    assert t_test_power(10, 0.9, 1.0) == pytest.approx(found, abs=0.025)
    d = rng.normal(0.9, 1.0, size=(4000, 10))
    found = (stats.ttest_1samp(d, 0.0, axis=1).pvalue < 0.05).mean()
    assert t_test_power(10, 0.9, 1.0, paired=True) == pytest.approx(found, abs=0.025)


def test_bad_input_is_refused():
    for bad in [dict(delta=0.0, sd=1.0), dict(delta=0.1, sd=0.0), dict(delta=0.1, sd=1.0,
                                                                      power=1.0)]:
        with pytest.raises(ValueError):
            seeds_for_difference(**bad)


def test_pilot_power_reads_a_feedback_kinds_metrics_csv(tmp_path):
    path = tmp_path / "metrics.csv"
    rows = [("comparison", v) for v in (0.5, 0.7, 0.9)] + [("rating", v) for v in
                                                         (0.4, 0.6, 0.8)]
    rows += [("choice", 0.5), ("choice", 0.6), ("sac", 1.0)]
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["task", "kind", "budget", "seed", "normalized_return"])
        w.writerows([("T", k, 400, i, v) for i, (k, v) in enumerate(rows)])
    out = pilot_power(path, delta=0.1)
    by_kind = {r["kind"]: r for r in out}
    assert set(by_kind) == {"comparison", "rating", "choice"}  # the baseline is no kind
    assert by_kind["comparison"]["sd"] == pytest.approx(0.2)
    assert by_kind["choice"]["sd"] == "n < 3"
    assert by_kind["rating"]["pooled_sd"] == pytest.approx(0.2)  # choice's 2 seeds left out
    assert by_kind["rating"]["seeds_per_kind"] == seeds_for_difference(0.1, 0.2) == 64


def test_pilot_power_pairs_the_kinds_by_seed(tmp_path):
    path = tmp_path / "metrics.csv"
    base = [0.2, 0.9, 0.5, 0.7]  # a wide spread between seeds ...
    shift = [-0.30, -0.25, -0.35, -0.30]  # ... that the paired differences do not carry
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["task", "kind", "budget", "seed", "normalized_return"])
        w.writerows([("T", "comparison", 400, s, v) for s, v in enumerate(base)])
        w.writerows([("T", "rating", 400, s, v + d) for s, (v, d) in
                     enumerate(zip(base, shift, strict=True))])
    by_kind = {r["kind"]: r for r in pilot_power(path, delta=0.1)}
    sd = float(np.std(shift, ddof=1))
    assert by_kind["rating"]["diff_sd"] == pytest.approx(sd, abs=1e-3)
    assert by_kind["rating"]["paired_seeds"] == seeds_for_difference(0.1, sd, paired=True)
    assert by_kind["rating"]["paired_seeds"] < by_kind["rating"]["seeds_per_kind"]
    assert by_kind["comparison"]["paired_seeds"] == ""
