"""Generalizing a reproduction to a new start and end (the paper's key-point constraints moved).

The elastic map holds its key points at given targets (:class:`prefenvs.elmap.ElasticMap`'s
``targets``); everything else, the weights a user chose included, carries over. This module
turns "start here, end there" into targets for every key point:

- the first key point (the start) moves to ``start`` and the last (the end) to ``end``;
- an interior key point (a gripper event, an extremum, a user's index) moves by the blend of the
  two displacements at its fraction ``s`` of the demonstration's arc length,
  ``(1 - s) * (start - x_start) + s * (end - x_end)``, so a grasp halfway along the path moves
  half with the start and half with the end. With only the start moved, points near the end
  stay near where they were.

What the reused weights do with a moved key point is the elastic map's own trade-off: weights
that favour SSE keep the demonstrated path and bend sharply to the moved points, smooth
(jerk-favouring) weights spread the move over the whole path, so the front's options differ
even more on a new task than on the demonstration's (``generalization-<i>.png`` of the front
experiment shows it).

The paper only states that the key points are moved; the blend for interior key points is our
choice (a translation of the whole path when start and end move by the same vector, which
keeps the demonstrated shape). Pass ``targets=`` directly for any other rule.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["generalization_targets"]


def _point(value: Any, d: int, name: str) -> np.ndarray:
    p = np.asarray(value, dtype=np.float64)
    if p.shape != (d,):
        raise ValueError(f"{name} must be a point of shape ({d},) like the demonstration's "
                         f"waypoints, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be finite, got {p.tolist()}")
    return p


def generalization_targets(
    demo: np.ndarray,
    key_points: np.ndarray,
    start: Any = None,
    end: Any = None,
) -> np.ndarray:
    """Targets of every key point for a reproduction from ``start`` to ``end``.

    Args:
        demo: demonstration, shape (n, d).
        key_points: sorted constrained node indices, shape (k,), holding the start (0) and the
            end (n - 1), as :func:`prefenvs.elmap.key_points` returns them.
        start: new start position, shape (d,), in the demonstration's unit; ``None`` keeps it.
        end: new end position, shape (d,); ``None`` keeps it.

    Returns:
        Targets, shape (k, d): ``demo[key_points]`` moved as the module docstring says.

    Raises:
        ValueError: if a point has the wrong shape or is not finite, or the key points do not
            include the start and the end.
    """
    x = np.asarray(demo, dtype=np.float64)
    keys = np.asarray(key_points, dtype=np.int64)
    n, d = x.shape
    if keys.size < 2 or keys[0] != 0 or keys[-1] != n - 1:
        raise ValueError("the key points must include the start (0) and the end "
                         f"({n - 1}) to move them; got {keys.tolist()}")
    move_start = np.zeros(d) if start is None else _point(start, d, "start") - x[0]
    move_end = np.zeros(d) if end is None else _point(end, d, "end") - x[-1]
    arc = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(x, axis=0), axis=1))))
    s = arc[keys] / arc[-1] if arc[-1] > 0 else keys / (n - 1)
    s[0], s[-1] = 0.0, 1.0
    return x[keys] + (1.0 - s)[:, None] * move_start + s[:, None] * move_end
