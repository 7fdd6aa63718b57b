"""How different two reproductions look, and fronts thinned to options a person can tell apart.

A front of a few hundred non-dominated weight vectors holds many reproductions that differ by a
fraction of a percent of the demonstration's size: in preference space (the front min-max
normalized per objective) they sit far apart, on a plot they are one curve. A screen of three
such options asks a person to choose between identical pictures.

The visible difference of two reproductions y, z (each (n, d), node i against node i) is
``max_i ||y_i - z_i|| / extent`` with ``extent`` the diagonal of the demonstration's bounding
box: the largest gap between the two curves (same time index), as a fraction of the size of the
picture they are drawn in. On a 3-D plot some 300 px wide, 0.02 of the extent is about 6 px,
three line widths: :data:`DEFAULT_MIN_SEPARATION`.

:func:`thin_front` keeps a subset of the front in which every pair differs by at least that
floor (a farthest-point traversal in this distance, starting at the minimum-SSE point, so the
front's extremes come early); every screen drawn from it then shows options that differ. The
source paper shows front points without such a floor (its fronts differ visibly on their own,
its Fig. 5); thinning is our departure, ``min_separation=0`` keeps the whole front.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

DEFAULT_MIN_SEPARATION = 0.02
"""Default floor of the visible difference between any two options, fraction of the extent."""
DEFAULT_MIN_POINTS = 6
"""Fewest points a thinned front keeps (the floor is lowered, with a warning, to keep them)."""


def demo_extent(demo: np.ndarray) -> float:
    """Diagonal of the demonstration's axis-aligned bounding box, in the demo's units.

    Args:
        demo: shape (n, d).

    Returns:
        ``||max_i x_i - min_i x_i||_2`` (> 0 for any valid demonstration).
    """
    x = np.asarray(demo, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] < 2:
        raise ValueError(f"demo must have shape (n, d) with n >= 2, got {x.shape}")
    return float(np.linalg.norm(x.max(axis=0) - x.min(axis=0)))


def visible_difference(a: np.ndarray, b: np.ndarray, extent: float) -> np.ndarray:
    """Largest node-wise gap between reproductions, as a fraction of ``extent``.

    Args:
        a: reproductions, shape (..., n, d).
        b: reproductions, shape broadcastable to ``a``.
        extent: the demonstration's size (:func:`demo_extent`), > 0.

    Returns:
        ``max_i ||a_i - b_i|| / extent``, shape ``...`` (dimensionless).
    """
    if not extent > 0:
        raise ValueError(f"extent must be > 0, got {extent}")
    gap = np.linalg.norm(np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64),
                         axis=-1)
    return gap.max(axis=-1) / extent


def pairwise_difference(reproductions: np.ndarray, extent: float) -> np.ndarray:
    """Visible difference of every pair of reproductions, shape (k, k), zero diagonal.

    Args:
        reproductions: shape (k, n, d).
        extent: the demonstration's size, > 0.
    """
    y = np.asarray(reproductions, dtype=np.float64)
    return visible_difference(y[:, None], y[None, :], extent)


def min_pairwise_difference(reproductions: np.ndarray, extent: float) -> float:
    """Smallest visible difference between any two of k >= 2 reproductions (k, n, d)."""
    d = pairwise_difference(reproductions, extent)
    if len(d) < 2:
        raise ValueError(f"need at least 2 reproductions, got {len(d)}")
    return float(d[np.triu_indices(len(d), k=1)].min())


def farthest_point_order(reproductions: np.ndarray, extent: float, first: int = 0, *,
                         stop_below: float | None = None,
                         min_taken: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Farthest-point traversal of reproductions in the visible difference.

    Starting at ``first``, each next point is the one farthest from all points taken so far.
    Any prefix of the order is then a set whose pairs all differ by at least the radius at
    which its last point was taken.

    Args:
        reproductions: shape (M, n, d).
        extent: the demonstration's size, > 0.
        first: index of the starting point.
        stop_below: None (default) orders all M points; a number stops the traversal at the
            first point whose radius is below it, once ``min_taken`` points are taken (the
            radii only decrease, so the points after it would all be below too).
        min_taken: fewest points taken before ``stop_below`` may stop the traversal.

    Returns:
        ``order`` (K,) int64 and ``radii`` (K,), K = M unless ``stop_below`` stopped earlier:
        ``radii[k]`` is the visible difference between point ``order[k]`` and the nearest of
        ``order[:k]`` (``inf`` for the first); it does not increase along the order.
    """
    y = np.asarray(reproductions, dtype=np.float64)
    m = len(y)
    if not 0 <= first < m:
        raise ValueError(f"first must be in [0, {m}), got {first}")
    nearest = np.full(m, np.inf)
    taken = np.zeros(m, dtype=bool)
    order = np.empty(m, dtype=np.int64)
    radii = np.empty(m)
    nxt = first
    for k in range(m):
        order[k], radii[k] = nxt, nearest[nxt]
        if stop_below is not None and radii[k] < stop_below and k + 1 >= min_taken:
            return order[:k + 1], radii[:k + 1]
        taken[nxt] = True
        nearest = np.minimum(nearest, visible_difference(y, y[nxt], extent))
        nearest[taken] = -np.inf
        nxt = int(np.argmax(nearest))
    return order, radii


def thin_front(front, min_separation: float = DEFAULT_MIN_SEPARATION,
               min_points: int = DEFAULT_MIN_POINTS):
    """The largest farthest-point subset of a front whose options differ by ``min_separation``.

    Args:
        front: a :class:`prefenvs.elmap.front.ParetoFront`.
        min_separation: floor of the visible difference between any two kept points, a
            fraction of the demonstration's extent (see the module docstring); 0 keeps all.
        min_points: fewest points kept, >= 3 (a screen shows three). When the front has fewer
            points that far apart (a nearly straight demonstration leaves little to vary), the
            floor is lowered to the largest that keeps ``min_points`` and a warning says so.

    Returns:
        A new front of the kept points (sorted by SSE as every front), with
        ``min_separation`` set to the floor achieved (the smallest pairwise difference). Its
        preference space is normalized over the kept points.
    """
    if not min_separation >= 0 or not np.isfinite(min_separation):
        raise ValueError(f"min_separation must be a finite number >= 0, got {min_separation}")
    if int(min_points) != min_points or min_points < 3:
        raise ValueError(f"min_points must be an integer >= 3, got {min_points}")
    if min_separation == 0:
        return front
    extent = demo_extent(front.demo)
    reproductions = front.reproductions()
    first = int(np.argmin(front.objectives[:, 0]))
    wanted = min(int(min_points), len(front))
    # only the points down to the floor (and at least `wanted`) are needed: the rest is dropped
    order, radii = farthest_point_order(reproductions, extent, first,
                                        stop_below=min_separation, min_taken=wanted)
    count = int(np.sum(radii >= min_separation))
    if count < wanted:
        warnings.warn(
            f"only {count} front points differ pairwise by min_separation={min_separation:g} of "
            f"the extent; keeping {wanted}, which differ by {radii[wanted - 1]:.3g}",
            stacklevel=2)
        count = wanted
    keep = np.sort(order[:count])
    thinned = dataclasses.replace(
        front, weights=front.weights[keep], objectives=front.objectives[keep],
        min_separation=float(radii[count - 1]) if count > 1 else np.inf)
    thinned._elastic_map = front._elastic_map
    return thinned
