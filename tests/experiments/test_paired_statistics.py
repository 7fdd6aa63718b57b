"""Paired tests of a kind against its baseline: the t-test and TOST by hand, their limits."""

import math

import numpy as np
import pytest
from scipy import stats as sps

from prefenvs.experiments.stats import paired_difference, verdict


def _t_p(d, mu, side):
    """One-sample t p-value from its definition (mean, sd with ddof 1, Student t tails)."""
    d = np.asarray(d, float)
    t = (d.mean() - mu) / (d.std(ddof=1) / math.sqrt(d.size))
    df = d.size - 1
    if side == "two":
        return 2 * sps.t.sf(abs(t), df)
    return sps.t.sf(t, df) if side == "greater" else sps.t.cdf(t, df)


def test_paired_difference_matches_the_t_statistics_by_hand():
    d = [0.03, -0.01, 0.05, 0.02, 0.0, 0.04]
    row = paired_difference(d, bound=0.1)
    half = sps.t.ppf(0.975, 5) * np.std(d, ddof=1) / math.sqrt(6)
    assert row["n"] == 6 and row["mean_diff"] == pytest.approx(np.mean(d))
    assert (row["ci_low"], row["ci_high"]) == pytest.approx((np.mean(d) - half,
                                                             np.mean(d) + half))
    assert row["p"] == pytest.approx(_t_p(d, 0.0, "two"))
    want = max(_t_p(d, -0.1, "greater"), _t_p(d, 0.1, "less"))
    assert row["p_tost"] == pytest.approx(want) and row["p_tost"] < 0.05  # within +-0.1
    assert paired_difference(d, bound=0.02)["p_tost"] > 0.05  # not within +-0.02


def test_the_tost_margin_is_the_bound_where_tost_starts_to_show_equivalence():
    """``tost_margin`` against the TOST itself: just above it p_tost < 0.05, just below not;
    found independently by bisection on the bound of the two one-sided tests."""
    rng = np.random.default_rng(3)
    for d in ([0.03, -0.01, 0.05, 0.02, 0.0, 0.04], list(rng.normal(-0.2, 0.4, 16))):
        margin = paired_difference(d, bound=0.1)["tost_margin"]
        lo, hi = 0.0, 10.0
        for _ in range(60):  # the smallest bound with max of the two one-sided p < 0.05
            mid = (lo + hi) / 2
            if max(_t_p(d, -mid, "greater"), _t_p(d, mid, "less")) < 0.05:
                hi = mid
            else:
                lo = mid
        assert margin == pytest.approx(hi, abs=1e-9)
        assert paired_difference(d, bound=margin * 1.001)["p_tost"] < 0.05
        assert paired_difference(d, bound=margin * 0.999)["p_tost"] > 0.05
    assert paired_difference([-0.5] * 4, bound=0.1)["tost_margin"] == 0.5
    assert math.isnan(paired_difference([0.1, 0.2], bound=0.1)["tost_margin"])


def test_constant_differences_take_the_limits_and_small_n_gives_nothing():
    zero = paired_difference([0.0, 0.0, 0.0], bound=0.1)  # every seed at the same ceiling
    assert (zero["p"], zero["p_tost"]) == (1.0, 0.0)
    assert verdict(zero["mean_diff"], zero["p"], zero["p_tost"], zero["n"]) == "equivalent"
    shifted = paired_difference([-0.5] * 4, bound=0.1)
    assert (shifted["p"], shifted["p_tost"]) == (0.0, 1.0)
    assert verdict(shifted["mean_diff"], shifted["p"], shifted["p_tost"], 4) == "worse"
    small = paired_difference([0.1, 0.2], bound=0.1)
    assert small["n"] == 2 and all(math.isnan(small[k]) for k in ("p", "p_tost", "ci_low"))
    assert verdict(0.1, math.nan, math.nan, 2) == "n < 3"
    assert verdict(0.3, 0.2, 0.4, 8) == "undecided"
    assert verdict(-0.3, 0.01, 0.9, 8, higher_is_better=False) == "better"
