"""The statistics of every experiment table and report: means, intervals, two-sample tests.

One home, so that a runner's ``summary.md`` and a sweep's ``report.md`` compute the same
numbers the same way (all from :mod:`scipy.stats`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import stats

__all__ = [
    "MIN_N",
    "TESTS",
    "TEST_NAMES",
    "compare_samples",
    "mean_ci",
    "mean_se",
    "rank_sum_test",
    "summarize",
    "too_small",
    "with_ci",
]

MIN_N = 3
"""Fewest samples a confidence interval or a test is computed from (fewer: NaN, and tables say
the n is too small): with two samples a t interval spans +-12.7 SD and a rank test cannot
reach p < 0.05 in any direction, so neither tells a reader anything."""

TESTS = {
    "ranksums": lambda a, b, alt: stats.ranksums(a, b, alternative=alt),
    "mannwhitneyu": lambda a, b, alt: stats.mannwhitneyu(a, b, alternative=alt),
    "ttest": lambda a, b, alt: stats.ttest_ind(a, b, equal_var=True, alternative=alt),
    "welch": lambda a, b, alt: stats.ttest_ind(a, b, equal_var=False, alternative=alt),
}
"""Two-sample tests by name: ``(a, b, alternative) -> scipy result``."""
TEST_NAMES = {"ranksums": "Wilcoxon rank-sum", "mannwhitneyu": "Mann-Whitney U",
              "ttest": "Student t", "welch": "Welch t"}
"""How each test is named in a table."""


def mean_ci(values: np.ndarray, axis: int = 0, level: float = 0.95) -> tuple[np.ndarray, ...]:
    """Mean and the half-width of its Student-t confidence interval along ``axis``.

    The half-width is t_{(1+level)/2, n-1} * sd / sqrt(n) (sd with ddof 1); NaN for n <
    :data:`MIN_N`.

    Args:
        values: samples along ``axis`` (any shape).
        axis: the sample axis.
        level: confidence level in (0, 1).

    Returns:
        ``(mean, half_width)``, each of ``values``' shape without ``axis``.
    """
    v = np.asarray(values, dtype=np.float64)
    n = v.shape[axis]
    mean = v.mean(axis=axis)
    if n < MIN_N:
        return mean, np.full_like(mean, np.nan)
    sem = v.std(axis=axis, ddof=1) / np.sqrt(n)
    return mean, sem * stats.t.ppf(0.5 + level / 2, n - 1)


def summarize(values: Sequence[float], confidence: float = 0.95
              ) -> tuple[int, float, float, float, float]:
    """``(n, mean, sd, ci_low, ci_high)`` of a sample (SD: NaN below 2 values, CI: below 3).

    The interval is :func:`mean_ci`'s: mean +- t_{(1+confidence)/2, n-1} * sd / sqrt(n).
    """
    x = np.asarray(values, dtype=float).ravel()
    if x.size == 0:
        return 0, math.nan, math.nan, math.nan, math.nan
    mean, half = (float(v) for v in mean_ci(x, level=confidence))
    sd = float(x.std(ddof=1)) if x.size > 1 else math.nan
    return int(x.size), mean, sd, mean - half, mean + half


def mean_se(values: Sequence[float]) -> tuple[float, float]:
    """Mean and standard error (sd with ddof 1 over sqrt(n)); the error is 0 for one value."""
    a = np.asarray(values, dtype=float)
    se = float(a.std(ddof=1) / math.sqrt(a.size)) if a.size > 1 else 0.0
    return float(a.mean()), se


def compare_samples(a: Sequence[float], b: Sequence[float], test: str = "ranksums",
                    alternative: str = "two-sided") -> tuple[float, float]:
    """``(statistic, p-value)`` of a named two-sample test (a key of :data:`TESTS`).

    NaN when either sample has fewer than :data:`MIN_N` values.

    Raises:
        ValueError: for an unknown test.
    """
    if test not in TESTS:
        raise ValueError(f"test must be one of {sorted(TESTS)}, got {test!r}")
    if min(len(a), len(b)) < MIN_N:
        return math.nan, math.nan
    result = TESTS[test](np.asarray(a, float), np.asarray(b, float), alternative)
    return float(result.statistic), float(result.pvalue)


def rank_sum_test(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    """Wilcoxon rank-sum of two samples as the cup-and-ball paper reports it: ``(W, U, p)``.

    U and the two-sided p are :func:`scipy.stats.mannwhitneyu`'s; W = U + n_a (n_a + 1) / 2 is
    the rank sum of ``a``. When all values are equal there is nothing to rank:
    ``(nan, nan, 1.0)``; with fewer than :data:`MIN_N` values in a sample, all NaN.
    """
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if min(x.size, y.size) < MIN_N:
        return math.nan, math.nan, math.nan
    if np.ptp(np.concatenate([x, y])) == 0:
        return math.nan, math.nan, 1.0
    u, p = compare_samples(x, y, "mannwhitneyu")
    return u + x.size * (x.size + 1) / 2, u, p


def too_small(n: int, what: str = "n") -> str:
    """What a table says instead of a CI or p-value: ``"n = 2 < 3: too few for a CI or test"``."""
    return f"{what} = {n} < {MIN_N}: too few for a CI or test"


def with_ci(mean: float, half: float, n: int, spec: str = ".3g") -> str:
    """``"0.52 ± 0.07"`` (mean ± CI half-width), or ``"0.52 (n = 2 < 3: no CI)"``."""
    if n < MIN_N or not math.isfinite(half):
        return f"{mean:{spec}} (n = {n} < {MIN_N}: no CI)"
    return f"{mean:{spec}} ± {half:{spec}}"
