"""Key points: the demonstration nodes that a reproduction must pass through exactly.

The paper constrains "(i) the start and end points of the demonstrations, (ii) the maximum and
minimum points in each axis in Cartesian space, and (iii) any point the gripper is opened or
closed" (Sec. 2.1). That set is the default everywhere (``"paper"``; ``"extrema"`` is an older
name of it). ``"ends"`` (the start, the end and any gripper events, without the per-axis
extrema) is our departure, kept selectable: it leaves the reproduction free to leave the
demonstration's extent, so its fronts vary more. Measured on the bundled reaching
demonstration, the front's largest deviation from the demonstration is 11 % of the extent with
the paper's set and 25 % with the ends; on RAIL PUSHING/1 6 % and 32 %
(``python bench/option_separation.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np


def gripper_events(gripper: np.ndarray, threshold: float | None = None) -> np.ndarray:
    """Indices where a gripper signal switches between open and closed.

    Args:
        gripper: gripper signal, shape (n,) (or (n, 1)); binary or continuous (e.g. finger
            width in metres).
        threshold: level separating open from closed; ``None`` uses the midpoint of the
            signal's range.

    Returns:
        Sorted indices ``i`` of the first sample in each new state, shape (e,), dtype int64.
        A constant signal has no events.
    """
    g = np.asarray(gripper, dtype=np.float64)
    if g.ndim == 2 and g.shape[1] == 1:
        g = g[:, 0]
    if g.ndim != 1:
        raise ValueError(f"gripper must have shape (n,), got {g.shape}")
    if not np.all(np.isfinite(g)):
        raise ValueError("gripper must be finite (no NaN or inf)")
    level = 0.5 * (g.min() + g.max()) if threshold is None else float(threshold)
    state = g > level
    return np.flatnonzero(state[1:] != state[:-1]).astype(np.int64) + 1


KeyPointSet = Literal["paper", "ends", "extrema"]
"""A key-point set's name (:data:`KEY_POINT_SETS`)."""
KEY_POINT_SETS: tuple[str, ...] = ("paper", "ends", "extrema")
"""Named key-point sets: ``"paper"`` (start, end, per-axis extrema; the default), ``"ends"``
(start and end only, our departure) and ``"extrema"`` (an older name of ``"paper"``). Gripper
events are added to each when a gripper signal is given."""
DEFAULT_KEY_POINTS = "paper"
"""The default key-point set: the paper's (Sec. 2.1)."""


def key_points(
    demo: np.ndarray,
    gripper: np.ndarray | None = None,
    extra: Sequence[int] | np.ndarray | None = None,
    extrema: bool = True,
) -> np.ndarray:
    """Key points of a demonstration; by default the paper's set (Sec. 2.1).

    The start and the end, the per-axis argmin and argmax in Cartesian space (``extrema=True``,
    the default), the gripper open/close events when a gripper signal is given, and any
    user-supplied indices. ``extrema=False`` leaves out the per-axis extrema (the ``"ends"``
    set, our departure; see the module docstring).

    Args:
        demo: demonstration, shape (n, d).
        gripper: optional gripper signal, shape (n,); see :func:`gripper_events`.
        extra: optional further indices to constrain (negative indices count from the end).
        extrema: constrain the per-axis extrema (the paper's set).

    Returns:
        Sorted, de-duplicated node indices, shape (k,), dtype int64, with k >= 2.
    """
    x = np.asarray(demo, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] < 2:
        raise ValueError(f"demo must be a 2-D array (n, d) with n >= 2, got shape {x.shape}")
    n = x.shape[0]
    parts = [np.array([0, n - 1])]
    if extrema:
        parts += [np.argmin(x, axis=0), np.argmax(x, axis=0)]
    if gripper is not None:
        g = np.asarray(gripper)
        if g.shape[0] != n:
            raise ValueError(f"gripper must have one value per demo point ({n}), got {g.shape}")
        parts.append(gripper_events(g))
    if extra is not None:
        parts.append(validate_key_points(extra, n))
    return np.unique(np.concatenate(parts).astype(np.int64))


def check_key_point_set(which: str | Sequence[int] | np.ndarray, name: str = "key points") -> None:
    """Raise early when ``which`` is a string that names no key-point set.

    Raises:
        ValueError: naming the argument (``name``) and :data:`KEY_POINT_SETS`.
    """
    if isinstance(which, str) and which not in KEY_POINT_SETS:
        raise ValueError(f"{name} must be one of {KEY_POINT_SETS} or indices, got {which!r}")


def validate_key_points(indices: Sequence[int] | np.ndarray, n: int) -> np.ndarray:
    """Check user-given key-point indices against a demonstration of n nodes.

    Args:
        indices: integer indices, shape (k,); negative values count from the end.
        n: number of nodes.

    Returns:
        Sorted, de-duplicated, non-negative indices, shape (k',), dtype int64.

    Raises:
        ValueError: non-integer values or an index outside [-n, n).
    """
    idx = np.asarray(indices)
    if idx.ndim != 1:
        raise ValueError(f"key points must be a 1-D sequence of indices, got shape {idx.shape}")
    if idx.size and not np.issubdtype(idx.dtype, np.integer):
        if not np.all(np.mod(idx, 1) == 0):
            raise ValueError(f"key points must be integers, got {idx.tolist()}")
    idx = idx.astype(np.int64)
    bad = (idx < -n) | (idx >= n)
    if np.any(bad):
        raise ValueError(f"key point {int(idx[bad][0])} is out of range for a demo of {n} points")
    return np.unique(np.where(idx < 0, idx + n, idx))


def named_key_points(demo: np.ndarray, which: str | Sequence[int] | np.ndarray,
                     gripper: np.ndarray | None = None) -> np.ndarray:
    """Key points by name (``"paper"``, ``"ends"``, ``"extrema"``) or as explicit indices.

    Args:
        demo: demonstration, shape (n, d).
        which: a name of :data:`KEY_POINT_SETS` or indices (k,) (validated, the ends are not
            added).
        gripper: optional gripper signal (n,), whose events are added to a named set.

    Returns:
        Sorted node indices, shape (k,), int64.
    """
    check_key_point_set(which)
    if isinstance(which, str):
        return key_points(demo, gripper=gripper, extrema=which != "ends")
    return validate_key_points(which, np.asarray(demo).shape[0])
