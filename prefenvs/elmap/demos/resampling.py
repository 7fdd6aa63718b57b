"""Resampling a demonstration, and a per-point signal beside it, equally in arc length."""

from __future__ import annotations

from typing import Any

import numpy as np

from prefenvs.elmap.demos.validation import _check_n, validate_demonstration

__all__ = ["resample", "resample_signal"]


def resample(demo: Any, n: int) -> np.ndarray:
    """Resample a demonstration to ``n`` points equally spaced in arc length.

    The polyline through the waypoints is parametrized by cumulative Euclidean arc length and
    linearly interpolated at ``n`` equally spaced arc-length positions, so consecutive output
    points are equally far apart *along the polyline* (their straight-line distance is shorter
    where a corner is cut). Repeated consecutive points (zero-length segments, e.g. a robot at
    rest) are skipped. The first and last points are kept exactly.

    Args:
        demo: waypoints, array-like of shape ``(T, d)``, ``T >= 5``, any unit (metres for
            positions); checked with :func:`validate_demonstration`.
        n: number of output points, an integer ``>= 5``.

    Returns:
        float64 array of shape ``(n, d)`` in the unit of ``demo``.

    Raises:
        TypeError: if ``n`` is not an integer.
        ValueError: if ``n < 5``.
        DemonstrationError: if ``demo`` is not a valid demonstration.
    """
    n = _check_n(n)
    pts = validate_demonstration(demo)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)  # (T-1,)
    # Keep a point only if it differs from its predecessor: the kept arc-length positions are
    # then strictly increasing, which np.interp needs.
    keep = np.concatenate(([True], seg > 0.0))
    arc = np.concatenate(([0.0], np.cumsum(seg)))[keep]
    pts_kept = pts[keep]
    total = arc[-1]
    targets = np.linspace(0.0, total, n)
    out = np.empty((n, pts.shape[1]), dtype=np.float64)
    for j in range(pts.shape[1]):
        out[:, j] = np.interp(targets, arc, pts_kept[:, j])
    out[0] = pts[0]
    out[-1] = pts[-1]
    return out


def resample_signal(demo: Any, signal: Any, n: int) -> np.ndarray:
    """Carry a per-point signal (a gripper channel) through :func:`resample`.

    Each of the ``n`` arc-length positions :func:`resample` places takes the value of the last
    original waypoint at or before it (zero-order hold), so a binary open/closed signal stays
    binary and a switch that happens while the arm is at rest (repeated positions) lands on
    the first resampled point after that place on the path.

    Args:
        demo: waypoints, shape ``(T, d)``, as given to :func:`resample`.
        signal: one value per waypoint, shape ``(T,)``.
        n: number of output points, an integer ``>= 5``.

    Returns:
        float64 array of shape ``(n,)``, aligned with ``resample(demo, n)``.
    """
    n = _check_n(n)
    pts = validate_demonstration(demo)
    values = np.asarray(signal, dtype=np.float64)
    if values.shape != (pts.shape[0],):
        raise ValueError(
            f"signal must have one value per waypoint, shape ({pts.shape[0]},), got {values.shape}"
        )
    arc = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))))
    at = np.linspace(0.0, arc[-1], n)
    source = np.searchsorted(arc, at, side="right") - 1
    out = values[np.clip(source, 0, values.size - 1)]
    out[-1] = values[-1]
    return out
