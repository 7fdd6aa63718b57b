"""Elastic-map reproduction of a demonstration as a constrained banded quadratic program.

A reproduction ``y`` (n x d) of a demonstration ``x`` (n x d) minimizes

    a1 ||x - y||² + a2 ||E(x - y)||² + a3 ||R(x - y)||² + a4 ||E y||² + a5 ||R y||²

subject to ``y[k] = x[k]`` (or a given target) at the key points ``k``, where ``E`` is the
(n-1) x n first-difference and ``R`` the (n-2) x n second-difference matrix. The five weights
are, in order: Cartesian, tangent, Laplacian (approximation terms) and stretching, bending
(smoothness terms).

Writing ``y = x + z`` the stationarity condition is

    H z = -(a4 E'E + a5 R'R) x,   H = a1 I + (a2 + a4) E'E + (a3 + a5) R'R,

so ``H`` is a linear combination of three fixed banded matrices (bandwidth 2) and the
right-hand side of two fixed vectors. Eliminating the constrained rows leaves a reduced
symmetric positive definite pentadiagonal system on the free nodes, which is solved with one
LAPACK banded Cholesky (``dpbsv``) for all d axes. This is exact for the constraints (they are
not penalties) and better conditioned than the (n + k) saddle-point KKT system; the dense KKT
solve in :mod:`prefenvs.elmap.reference` is kept as the test oracle.

For a whole population of weight vectors the reduced systems are stacked into one block
diagonal banded matrix (blocks do not couple because the band entries that would link them
are zero), so a population costs a single LAPACK call.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.linalg import lapack

from prefenvs.elmap.demos import validate_demonstration
from prefenvs.elmap.keypoints import key_points as default_key_points
from prefenvs.elmap.keypoints import validate_key_points

N_WEIGHTS = 5
WEIGHT_NAMES = ("cartesian", "tangent", "laplacian", "stretching", "bending")


def normalize_weights(weights: np.ndarray) -> np.ndarray:
    """Check and scale weight vectors so that the largest weight of each is 1.

    Only the ratios of the weights change the reproduction; scaling by the maximum keeps every
    coefficient of the system in [0, 1].

    Args:
        weights: shape (5,) or (P, 5), non-negative and finite, not all zero per row.

    Returns:
        Array of the same shape, float64, each row divided by its maximum.

    Raises:
        ValueError: wrong shape, NaN/inf, negative entries or an all-zero row.
    """
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim not in (1, 2) or w.shape[-1] != N_WEIGHTS:
        raise ValueError(
            f"weights must have shape (5,) or (P, 5) in the order {WEIGHT_NAMES}, "
            f"got shape {w.shape}"
        )
    if not np.all(np.isfinite(w)):
        raise ValueError(f"weights must be finite, got {w.tolist()}")
    if np.any(w < 0):
        raise ValueError(f"weights must be non-negative, got {w.tolist()}")
    peak = w.max(axis=-1, keepdims=True)
    if np.any(peak == 0):
        raise ValueError("weights must not all be zero (only their ratios matter)")
    return w / peak


@functools.lru_cache(maxsize=64)
def _difference_gram_bands(n: int, order: int) -> np.ndarray:
    """Lower banded storage (3, n) of D'D for the order-1 or order-2 difference matrix D.

    Cached per (n, order) and returned read-only: every demonstration of n nodes shares it.
    """
    stencil = np.diff(np.eye(order + 1), n=order, axis=0)[0]  # [-1, 1] or [1, -2, 1]
    bands = np.zeros((3, n))
    m = n - order  # rows of D; row r touches columns r .. r + order
    for i in range(order + 1):
        for j in range(i + 1):  # lower triangle: (D'D)[r + i, r + j] += s_i s_j
            bands[i - j, j : j + m] += stencil[i] * stencil[j]
    bands.flags.writeable = False
    return bands


def _reduce_bands(bands: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Lower banded storage of the principal submatrix on the sorted index set ``free``.

    Args:
        bands: (3, n) lower banded storage of a symmetric matrix with bandwidth 2.
        free: sorted indices (m,).

    Returns:
        (3, m) lower banded storage; entries beyond the end are zero.
    """
    m = free.size
    out = np.zeros((3, m))
    out[0] = bands[0, free]
    for offset in (1, 2):
        if m <= offset:
            continue
        gap = free[offset:] - free[:-offset]  # original distance of reduced neighbours
        near = gap <= 2
        out[offset, : m - offset][near] = bands[gap[near], free[:-offset][near]]
    return out


def _band_matvec(bands: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Product of the symmetric banded matrix (lower storage (3, n)) with v (n, d)."""
    out = bands[0][:, None] * v
    for offset in (1, 2):
        b = bands[offset, :-offset][:, None]
        out[offset:] += b * v[:-offset]
        out[:-offset] += b * v[offset:]
    return out


class ElasticMap:
    """A demonstration with its key points, prepared for fast repeated reproduction.

    Building the object precomputes everything that does not depend on the weights, so that
    :meth:`reproduce` and :meth:`reproduce_many` cost one banded Cholesky each.

    Args:
        demo: demonstration, shape (n, d), float (any unit; metres for the bundled demos).
        key_points: indices of constrained nodes, shape (k,); ``None`` uses
            :func:`prefenvs.elmap.key_points` (the paper's set: start, end, per-axis extrema).
        targets: values the key points are held at, shape (k, d); ``None`` holds them at the
            demonstration (reproduction). Other targets generalize the skill to new start or
            goal positions.
    """

    def __init__(
        self,
        demo: np.ndarray,
        key_points: np.ndarray | list[int] | None = None,
        targets: np.ndarray | None = None,
    ) -> None:
        x = _as_demo(demo)
        n, d = x.shape
        keys = default_key_points(x) if key_points is None else validate_key_points(key_points, n)
        self.demo = x
        self.key_points = keys
        free = np.setdiff1d(np.arange(n), keys, assume_unique=True)
        self.free = free
        self._basis = np.stack(
            [
                np.vstack([np.ones(n), np.zeros((2, n))]),
                _difference_gram_bands(n, 1),
                _difference_gram_bands(n, 2),
            ]
        )  # (3, 3, n): I, E'E, R'R in lower banded storage
        self._reduced = np.stack([_reduce_bands(b, free) for b in self._basis])  # (3, 3, m)
        ete_x = _band_matvec(self._basis[1], x)
        rtr_x = _band_matvec(self._basis[2], x)
        self._rhs_stretch = -ete_x[free]  # multiplies a4
        self._rhs_bend = -rtr_x[free]  # multiplies a5
        # Moving the key points to new targets adds -H_FK z_K to the right-hand side.
        self._shift = np.zeros((3, free.size, d))
        if targets is not None:
            t = np.asarray(targets, dtype=np.float64)
            if t.shape != (keys.size, d):
                raise ValueError(
                    f"targets must have shape (k, d) = ({keys.size}, {d}), got {t.shape}"
                )
            if not np.all(np.isfinite(t)):
                raise ValueError("targets must be finite")
            z_keys = np.zeros((n, d))
            z_keys[keys] = t - x[keys]
            for i, bands in enumerate(self._basis):
                self._shift[i] = -_band_matvec(bands, z_keys)[free]
            self._z_keys = z_keys[keys]
        else:
            self._z_keys = np.zeros((keys.size, d))

    @property
    def n(self) -> int:
        """Number of nodes of the demonstration."""
        return self.demo.shape[0]

    def reproduce(self, weights: np.ndarray) -> np.ndarray:
        """Reproduction for one weight vector.

        Args:
            weights: (a1..a5), shape (5,), non-negative; only ratios matter.

        Returns:
            Reproduction, shape (n, d), equal to the targets at the key points.
        """
        w = normalize_weights(weights)
        if w.ndim != 1:
            raise ValueError(f"reproduce takes one weight vector (5,), got shape {w.shape}")
        return self.reproduce_many(w[None])[0]

    def reproduce_many(self, weights: np.ndarray) -> np.ndarray:
        """Reproductions for a population of weight vectors with one banded factorization.

        Args:
            weights: shape (P, 5), non-negative; each row is scaled to max 1.

        Returns:
            Reproductions, shape (P, n, d).
        """
        w = normalize_weights(weights)
        if w.ndim != 2:
            raise ValueError(f"reproduce_many takes weights of shape (P, 5), got {w.shape}")
        p = w.shape[0]
        n, d = self.demo.shape
        m = self.free.size
        out = np.broadcast_to(self.demo, (p, n, d)).copy()
        out[:, self.key_points] += self._z_keys
        if m == 0:
            return out
        coef = np.stack([w[:, 0], w[:, 1] + w[:, 3], w[:, 2] + w[:, 4]], axis=1)  # (P, 3)
        ab = np.einsum("pc,cbm->bpm", coef, self._reduced).reshape(3, p * m)
        rhs = (
            w[:, 3, None, None] * self._rhs_stretch
            + w[:, 4, None, None] * self._rhs_bend
            + np.einsum("pc,cmd->pmd", coef, self._shift)
        ).reshape(p * m, d)
        _, z, info = lapack.dpbsv(ab, rhs, lower=1, overwrite_ab=1, overwrite_b=1)
        if info != 0:
            raise np.linalg.LinAlgError(
                "elastic-map system is not positive definite "
                f"(LAPACK dpbsv info={info}); with zero Cartesian weight at least two key "
                "points are needed"
            )
        out[:, self.free] += z.reshape(p, m, d)
        return out


def _as_demo(demo: np.ndarray) -> np.ndarray:
    """The demonstration checked like a loaded one (DemonstrationError names the problem)."""
    return validate_demonstration(demo)


def reproduce(
    demo: np.ndarray,
    weights: np.ndarray,
    key_points: np.ndarray | list[int] | None = None,
    *,
    targets: np.ndarray | None = None,
) -> np.ndarray:
    """Reproduce a demonstration with the elastic-map energies and key-point constraints.

    Args:
        demo: demonstration, shape (n, d).
        weights: (a1..a5) in the order Cartesian, tangent, Laplacian, stretching, bending;
            shape (5,), non-negative, only ratios matter.
        key_points: constrained node indices, shape (k,); ``None`` = :func:`key_points(demo)`.
        targets: values at the key points, shape (k, d); ``None`` = the demonstration's.

    Returns:
        Reproduction, shape (n, d).

    For many weight vectors on one demonstration build an :class:`ElasticMap` once and call
    :meth:`ElasticMap.reproduce_many`.
    """
    return ElasticMap(demo, key_points, targets).reproduce(weights)
