"""The statistics of every experiment table and report: means, intervals, two-sample tests.

One home, so that a runner's ``summary.md`` and a sweep's ``report.md`` compute the same
numbers the same way (all from :mod:`scipy.stats`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from scipy import stats

__all__ = [
    "MIN_N",
    "TESTS",
    "TEST_NAMES",
    "compare_samples",
    "holm_by_family",
    "holm",
    "holm_verdicts",
    "mean_ci",
    "paired_difference",
    "mean_se",
    "rank_sum_test",
    "summarize",
    "too_small",
    "verdict",
    "versus_cell",
    "VERDICTS",
    "CLAIMS",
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


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values (NaN stays NaN and is not counted).

    scipy.stats has Benjamini-Hochberg (``false_discovery_control``) but no Holm, which
    controls the family-wise error rate that paired tests against one baseline need.
    """
    p = np.asarray(pvalues, dtype=float)
    out = np.full_like(p, np.nan)
    ok = np.flatnonzero(np.isfinite(p))
    m = len(ok)
    order = ok[np.argsort(p[ok], kind="stable")]
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out.tolist()


def paired_difference(differences: Sequence[float], bound: float, alpha: float = 0.05
                      ) -> dict[str, float]:
    """Paired t-test and TOST of per-seed differences (a kind minus its baseline, same seed).

    Returns ``n``, ``mean_diff`` with its 95 % t interval (``ci_low``, ``ci_high``), ``p``
    (two-sided :func:`scipy.stats.ttest_1samp` against 0), ``p_tost`` (two one-sided
    t-tests against -bound and +bound, each at the level it is compared with; the larger p)
    and ``tost_margin``: the smallest bound the data show equivalence within at ``alpha``,
    |mean| + t(1 - alpha, n - 1) se, the far end of the 1 - 2 alpha interval, so that
    ``p_tost < alpha`` exactly when ``bound > tost_margin``. An undecided comparison is still a
    stated conclusion through it: "equivalent within +-tost_margin".
    All NaN below :data:`MIN_N` differences. When every difference is the same value c the
    t statistics are infinite: p is 1 for c = 0 and 0 otherwise, p_tost is 0 when
    |c| < bound and 1 otherwise, and the margin is |c| (the limits as the spread goes to 0).
    """
    d = np.asarray(differences, dtype=float)
    row = {"n": int(d.size), "mean_diff": math.nan, "ci_low": math.nan, "ci_high": math.nan,
           "p": math.nan, "p_tost": math.nan, "tost_margin": math.nan}
    if d.size < MIN_N:
        return row
    mean, half = (float(x) for x in mean_ci(d))
    row.update(mean_diff=mean, ci_low=mean - half, ci_high=mean + half)
    if np.ptp(d) == 0:
        row["p"] = 1.0 if mean == 0 else 0.0
        row["p_tost"] = 0.0 if abs(mean) < bound else 1.0
        row["tost_margin"] = abs(mean)
        return row
    row["p"] = float(stats.ttest_1samp(d, 0.0).pvalue)
    lo = stats.ttest_1samp(d, -bound, alternative="greater").pvalue
    hi = stats.ttest_1samp(d, bound, alternative="less").pvalue
    row["p_tost"] = float(max(lo, hi))
    row["tost_margin"] = abs(mean) + float(mean_ci(d, level=1 - 2 * alpha)[1])
    return row


VERDICTS = ("better", "worse", "negligible", "equivalent", "undecided")
"""The outcomes of a paired comparison against a declared smallest difference of interest:

- ``better`` / ``worse``: told apart after correction, and not equivalent within the bound
  (a difference that matters, or may);
- ``negligible``: told apart after correction, but equivalent within the bound (real, and
  smaller than the difference that matters);
- ``equivalent``: equivalent within the bound, not told apart;
- ``undecided``: neither.

Only ``better`` and ``worse`` are differences a report may call one kind "beating" another.
"""
CLAIMS = ("better", "worse", "negligible", "equivalent")
"""The verdicts that claim something (``undecided`` and ``n < 3`` claim nothing)."""


def verdict(mean_diff: float, p_corrected: float, p_tost: float, n: int,
            higher_is_better: bool = True, alpha: float = 0.05) -> str:
    """What a paired comparison concludes, against its smallest difference of interest.

    Args:
        mean_diff: the mean paired difference (a kind minus its baseline).
        p_corrected: the two-sided p of "no difference", corrected for the family (Holm, or
            a sequential correction for a run with several looks).
        p_tost: the TOST p against +-the smallest difference of interest
            (:func:`paired_difference`'s ``p_tost`` at that bound).
        n: paired samples.
        higher_is_better: False for a distance (EPIC): a negative difference is ``better``.
        alpha: the level of both tests.

    Returns:
        One of :data:`VERDICTS`, or ``"n < 3"``. A difference is ``better``/``worse`` only when
        the data do not also show it smaller than the bound (then it is ``negligible``).
    """
    if n < MIN_N:
        return f"n < {MIN_N}"
    different = math.isfinite(p_corrected) and p_corrected < alpha
    equivalent = math.isfinite(p_tost) and p_tost < alpha
    if different and equivalent:
        return "negligible"
    if different:
        return "better" if (mean_diff > 0) == higher_is_better else "worse"
    if equivalent:
        return "equivalent"
    return "undecided"


def holm_verdicts(tests: list[dict[str, Any]], alpha: float = 0.05,
                  higher_is_better: Callable[[dict[str, Any]], bool] = lambda t: True
                  ) -> list[dict[str, Any]]:
    """Correct one family of test rows by Holm and give each its :func:`verdict`, in place.

    Each row needs ``p``, ``mean_diff``, ``p_tost`` and ``n``; it gains ``p_holm`` and
    ``verdict``. ``higher_is_better``: per row, whether a positive difference is better.
    Returns ``tests``.
    """
    for t, ph in zip(tests, holm([t["p"] for t in tests]), strict=True):
        t["p_holm"] = ph
        t["verdict"] = verdict(t["mean_diff"], ph, t["p_tost"], t["n"], higher_is_better(t),
                               alpha)
    return tests


def holm_by_family(tests: list[dict[str, Any]], metrics: Sequence[str], alpha: float = 0.05,
                   higher_is_better: Callable[[dict[str, Any]], bool] = lambda t: True
                   ) -> list[dict[str, Any]]:
    """:func:`holm_verdicts` over a run's declared family and, apart, each other metric.

    The rows whose ``family`` is ``"primary"`` are one Holm family; the ``"secondary"`` rows
    are corrected within their ``metric`` (one family per entry of ``metrics``). In place;
    returns ``tests``.
    """
    groups = [[t for t in tests if t["family"] == "primary"]] + [
        [t for t in tests if t["family"] == "secondary" and t["metric"] == m] for m in metrics]
    for group in groups:
        holm_verdicts(group, alpha, higher_is_better)
    return tests


def versus_cell(t: Mapping[str, Any], digits: int = 2) -> str:
    """A test as a table cell: ``"negligible: +0.035 [+0.021, +0.049] vs +-0.05, p 0.01"``.

    The verdict, the difference with its CI beside the bound, Holm's p; an undecided test also
    gives the bound it is equivalent within (``tost_margin``), and a test over several looks
    its sequential p. Just the verdict where there is no test (n < 3).
    """
    if t["n"] < MIN_N or not math.isfinite(t["p_holm"]):
        return str(t["verdict"])
    f = f"+.{digits}f"
    cell = (f"{t['verdict']}: {t['mean_diff']:{f}} [{t['ci_low']:{f}}, {t['ci_high']:{f}}] "
            f"vs +-{t['bound']:g}, p {t['p_holm']:.2g}")
    if int(t.get("looks", 1)) > 1:
        cell += f", sequential p {t['p_sequential']:.2g} over {int(t['looks'])} looks"
    if t["verdict"] == "undecided" and math.isfinite(t["tost_margin"]):
        cell += f"; equivalent within +-{t['tost_margin']:.{digits}f}"
    return cell


def too_small(n: int, what: str = "n") -> str:
    """What a table says instead of a CI or p-value: ``"n = 2 < 3: too few for a CI or test"``."""
    return f"{what} = {n} < {MIN_N}: too few for a CI or test"


def with_ci(mean: float, half: float, n: int, spec: str = ".3g") -> str:
    """``"0.52 ± 0.07"`` (mean ± CI half-width), or ``"0.52 (n = 2 < 3: no CI)"``."""
    if n < MIN_N or not math.isfinite(half):
        return f"{mean:{spec}} (n = {n} < {MIN_N}: no CI)"
    return f"{mean:{spec}} ± {half:{spec}}"
