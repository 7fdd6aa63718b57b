"""Conventions every experiment figure follows: what a band is, integer counts, labelled axes.

- a curve over seeds is the mean with a Student-t band of the mean (:func:`mean_band`), and its
  legend says so: "mean of 5 seeds; band = 95 % CI" (:func:`band_note`); below
  :data:`~prefenvs.experiments.stats.MIN_N` seeds there is no band, and the legend says that;
- axes that count (queries, labels, executions) get integer ticks (:func:`integer_ticks`);
- every panel names both axes with units (:func:`check_labelled` finds a panel that does not).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from prefenvs.experiments.stats import MIN_N, mean_ci

__all__ = ["band_note", "check_labelled", "integer_ticks", "mean_band"]


def band_note(n: int | Iterable[int], level: float = 0.95, unit: str = "seeds",
              what: str = "band") -> str:
    """The legend's note on a mean curve: ``"mean of 5 seeds; band = 95 % CI"``.

    Args:
        n: samples per curve (one count, or one per curve: their range is given).
        level: the band's confidence level.
        unit: what a sample is ("seeds", "users", "runs").
        what: how the interval is drawn ("band", "bars").
    """
    ns = sorted({int(n)} if isinstance(n, (int, np.integer)) else {int(k) for k in n})
    count = str(ns[0]) if len(ns) == 1 else f"{ns[0]}-{ns[-1]}"
    if ns[-1] < MIN_N:
        return f"mean of {count} {unit}; no {what} (n < {MIN_N})"
    low = f" (none where n < {MIN_N})" if ns[0] < MIN_N else ""
    return f"mean of {count} {unit}; {what} = {level * 100:g} % CI{low}"


def mean_band(ax: Any, x: np.ndarray, samples: np.ndarray, label: str, level: float = 0.95,
              **line: Any) -> Any:
    """Plot the mean of ``samples`` (n, m) against ``x`` (m,) with its CI band; return the line.

    The band is :func:`~prefenvs.experiments.stats.mean_ci`'s Student-t interval, drawn only
    for n >= :data:`~prefenvs.experiments.stats.MIN_N`.
    """
    mean, half = mean_ci(np.asarray(samples, dtype=float), axis=0, level=level)
    (handle,) = ax.plot(x, mean, label=label, **line)
    if np.isfinite(half).any():
        ax.fill_between(x, mean - half, mean + half, color=handle.get_color(), alpha=0.2,
                        lw=0)
    return handle


def integer_ticks(ax: Any, axis: str = "x") -> None:
    """Ticks at whole numbers only on ``axis`` ("x" or "y"): for counts of queries or labels."""
    from matplotlib.ticker import MaxNLocator

    getattr(ax, f"{axis}axis").set_major_locator(MaxNLocator(integer=True))


def check_labelled(fig: Any) -> list[str]:
    """Titles (or positions) of the panels of ``fig`` with an unnamed axis; [] when all are named.

    Colour bars and empty panels are skipped; a 3-D panel needs its z label too.
    """
    missing = []
    for k, ax in enumerate(fig.axes):
        if not ax.has_data() or ax.get_label() == "<colorbar>":
            continue
        labels = [ax.get_xlabel(), ax.get_ylabel()]
        if hasattr(ax, "get_zlabel"):
            labels.append(ax.get_zlabel())
        if not all(label.strip() for label in labels):
            missing.append(ax.get_title() or f"panel {k}")
    return missing
