"""Checking a demonstration array: shape, dtype, finiteness, motion and scale.

A demonstration is a float64 array of shape ``(n, d)``: ``n >= 5`` waypoints in ``d >= 1``
dimensions (positions in metres for the bundled and RAIL demonstrations).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from oracles.errors import DemonstrationError

__all__ = ["MAX_MAGNITUDE", "MIN_EXTENT", "MIN_POINTS", "validate_demonstration"]

MIN_POINTS = 5
"""Fewest waypoints a demonstration may have (the elastic map needs third differences)."""

MAX_MAGNITUDE = 1e100
"""Largest |value| a demonstration may hold. The objectives square differences (SSE, jerk), so
values near 1e300 overflow them to inf; at 1e100 the squares (1e200, times the jerk stencil's
64 and the number of points) stay far inside float64."""
MIN_EXTENT = 1e-100
"""Smallest extent (largest ``max - min`` over the columns) a moving demonstration may have.
Near 1e-300 the squared differences underflow to 0 and every objective reads 0; at 1e-100 the
squared third differences of a million points (1e-236) are still normal floats."""


def validate_demonstration(array: Any, name: str = "demonstration") -> np.ndarray:
    """Check a demonstration and return it as a fresh C-contiguous float64 array.

    Use this for arrays that users pass directly; :func:`load_demonstration` applies it to
    everything it reads.

    Args:
        array: waypoints, array-like of shape ``(n, d)`` with ``n >= 5`` and ``d >= 1``, any
            real numeric dtype (units are kept; metres for positions).
        name: how error messages name the source, e.g. a file path. Default
            ``"demonstration"``.

    Returns:
        A copy of ``array`` as float64, shape ``(n, d)``; the caller's array is never aliased.

    Raises:
        DemonstrationError: if ``array`` is not numeric, not 2-D (a 1-D array of shape ``(n,)``
            should be reshaped with ``reshape(-1, 1)``), has fewer than 5 points or no columns,
            holds NaN or inf (the message gives the first bad row), if all points are
            identical, or if its values are too large (beyond :data:`MAX_MAGNITUDE`) or it moves
            too little (less than :data:`MIN_EXTENT`) for finite, non-zero objectives.
    """
    if isinstance(array, (str, bytes, os.PathLike)):
        raise DemonstrationError(
            f"{name}: expected an array of shape (n, d), got the path {os.fsdecode(array)!r}; "
            "use load_demonstration(path) to read a file"
        )
    try:
        arr = np.asarray(array)
    except (TypeError, ValueError) as exc:
        raise DemonstrationError(
            f"{name}: cannot be converted to an array of shape (n, d) "
            f"(rows of different lengths?): {exc}"
        ) from exc
    if arr.dtype.kind == "c":
        raise DemonstrationError(f"{name}: must be real-valued, got complex dtype {arr.dtype}")
    if arr.dtype.kind == "O":
        try:
            arr = arr.astype(np.float64)
        except (TypeError, ValueError) as exc:
            raise DemonstrationError(
                f"{name}: must be numeric, got an object array that cannot be converted to "
                f"float64 ({exc})"
            ) from exc
    elif arr.dtype.kind not in "iuf":
        raise DemonstrationError(f"{name}: must be numeric, got dtype {arr.dtype}")

    if arr.ndim == 1:
        raise DemonstrationError(
            f"{name}: must be a 2-D array of shape (n, d), got a 1-D array of shape {arr.shape}; "
            "for a one-dimensional signal use array.reshape(-1, 1)"
        )
    if arr.ndim != 2:
        raise DemonstrationError(
            f"{name}: must be a 2-D array of shape (n, d), got shape {arr.shape}"
        )
    n, d = arr.shape
    if d == 0:
        raise DemonstrationError(f"{name}: has no columns (shape {arr.shape}); need d >= 1")
    if n < MIN_POINTS:
        hint = "; is it transposed? try array.T" if d >= MIN_POINTS else ""
        raise DemonstrationError(
            f"{name}: has {n} points, needs at least {MIN_POINTS} (shape {arr.shape}){hint}"
        )

    arr = np.array(arr, dtype=np.float64, order="C", copy=True)
    bad = ~np.isfinite(arr)
    if bad.any():
        bad_rows = np.flatnonzero(bad.any(axis=1))
        row = int(bad_rows[0])
        col = int(np.flatnonzero(bad[row])[0])
        value = arr[row, col]
        what = "NaN" if np.isnan(value) else ("inf" if value > 0 else "-inf")
        raise DemonstrationError(
            f"{name}: contains {what} at row {row}, column {col} (first of {bad_rows.size} "
            f"non-finite rows out of {n}); remove or interpolate the non-finite rows"
        )
    if not np.ptp(arr, axis=0).any():
        raise DemonstrationError(
            f"{name}: all {n} points are identical ({arr[0].tolist()}); a demonstration must move"
        )
    biggest = float(np.abs(arr).max())
    if biggest > MAX_MAGNITUDE:
        row, col = (int(i) for i in np.unravel_index(np.abs(arr).argmax(), arr.shape))
        raise DemonstrationError(
            f"{name}: holds {arr[row, col]:.3g} at row {row}, column {col}; values beyond "
            f"+-{MAX_MAGNITUDE:g} overflow the squared objectives (SSE, jerk) to inf, so "
            "rescale the demonstration (e.g. to metres) first"
        )
    extent = float(np.ptp(arr, axis=0).max())
    if extent < MIN_EXTENT:
        raise DemonstrationError(
            f"{name}: spans only {extent:.3g} (largest max - min over the columns); below "
            f"{MIN_EXTENT:g} the squared objectives underflow to 0, so rescale the "
            "demonstration (e.g. to metres) first"
        )
    return arr


def _check_n(n: Any) -> int:
    """Return ``n`` as an int after checking it is an integer >= MIN_POINTS."""
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"n must be an integer >= {MIN_POINTS}, got {n!r} ({type(n).__name__})")
    if n < MIN_POINTS:
        raise ValueError(f"n must be an integer >= {MIN_POINTS}, got {n}")
    return int(n)
