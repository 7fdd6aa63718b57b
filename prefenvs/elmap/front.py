"""Meta-optimization of the five elastic-map weights and the resulting Pareto front.

:class:`ElmapProblem` is a vectorized pymoo problem: the decision variables are log10 of the
five weights (a whole population is reproduced with one banded solve per call) and the three
objectives are SSE, angular distance and jerk. :func:`pareto_front` runs NSGA-II (or NSGA-III)
on it and returns a :class:`ParetoFront`, whose min-max normalized objectives form the
preference space (the unit cube, lower is better on every axis).

The front is the non-dominated set of *every* evaluated weight vector, not only of the final
population: with three objectives the non-dominated set outgrows the population and NSGA-II's
crowding would otherwise discard front points it already paid for.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.algorithms.moo.nsga3 import NSGA3
from pymoo.core.problem import Problem
from pymoo.indicators.hv import HV
from pymoo.optimize import minimize
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
from pymoo.util.ref_dirs import get_reference_directions

from prefenvs.elmap.budget import check_front_memory
from prefenvs.elmap.objectives import OBJECTIVE_NAMES, objectives
from prefenvs.elmap.solver import WEIGHT_NAMES, ElasticMap, normalize_weights

ALGORITHMS = ("nsga2", "nsga3")
FRONT_FORMAT_VERSION = 1


WEIGHT_SCALES = ("log10", "linear")
PAPER_LINEAR_BOUNDS = (0.0, 1e10)
"""The paper's decision box z_i in [0, 1e10], searched linearly (``weight_scale="linear"``)."""


class ElmapProblem(Problem):
    """pymoo problem: weights (5,) -> (SSE, angular, jerk), a population per call.

    Args:
        elastic_map: the prepared demonstration (see :class:`ElasticMap`).
        log10_bounds: search box for log10 of each weight, default (-6, 6), the range the
            reference code draws from, searched here in log space so that large ratios occur.
        weight_scale: ``"log10"`` (default, ours) searches log10 of the weights in
            ``log10_bounds``; ``"linear"`` searches the weights themselves in the paper's box
            [0, 1e10] (:data:`PAPER_LINEAR_BOUNDS`). Only weight ratios matter (the solver
            scales them to max 1), and a linear box rarely draws ratios beyond 1e3-1e4: on the
            bundled reaching demonstration its front deviates at most 1.2 % of the extent from
            the demonstration, the log box's 25 % (``python bench/option_separation.py``).

    Every evaluated point (as log10 weights) is appended to :attr:`archive_x` /
    :attr:`archive_f`.
    """

    def __init__(self, elastic_map: ElasticMap, log10_bounds: tuple[float, float] = (-6.0, 6.0),
                 weight_scale: str = "log10"):
        lo, hi = log10_bounds
        if not lo < hi:
            raise ValueError(f"log10_bounds must satisfy low < high, got {log10_bounds}")
        if weight_scale not in WEIGHT_SCALES:
            raise ValueError(f"weight_scale must be one of {WEIGHT_SCALES}, got {weight_scale!r}")
        if weight_scale == "linear":
            lo, hi = PAPER_LINEAR_BOUNDS
        super().__init__(n_var=len(WEIGHT_NAMES), n_obj=len(OBJECTIVE_NAMES), xl=lo, xu=hi)
        self.weight_scale = weight_scale
        self.elastic_map = elastic_map
        self.archive_x: list[np.ndarray] = []
        self.archive_f: list[np.ndarray] = []

    def weights_of(self, x: np.ndarray) -> np.ndarray:
        """Weights (P, 5) of decision vectors x (P, 5); a zero linear weight becomes 1e-12."""
        if self.weight_scale == "linear":
            return np.maximum(x, 1e-12 * PAPER_LINEAR_BOUNDS[1])
        return 10.0**x

    def _evaluate(self, x, out, *args, **kwargs):
        w = self.weights_of(x)
        x = np.log10(w)
        reproductions = self.elastic_map.reproduce_many(w)
        f = objectives(self.elastic_map.demo, reproductions)
        self.archive_x.append(np.array(x, dtype=np.float64))
        self.archive_f.append(f)
        out["F"] = f


def _min_max(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return values.min(axis=0), values.max(axis=0)


@dataclass
class ParetoFront:
    """The non-dominated reproductions of one demonstration.

    Attributes are arrays over the M front points, sorted by SSE.
    """

    demo: np.ndarray
    """Demonstration, shape (n, d)."""
    key_points: np.ndarray
    """Constrained node indices, shape (k,)."""
    weights: np.ndarray
    """Weights (a1..a5) of each front point scaled to max 1, shape (M, 5)."""
    objectives: np.ndarray
    """(SSE, angular, jerk) of each front point, shape (M, 3), lower is better."""
    algorithm: str = "nsga2"
    """Meta-optimizer that produced the front."""
    seed: int = 0
    """Seed of the meta-optimization."""
    n_evals: int = 0
    """Number of weight vectors evaluated."""
    min_separation: float = 0.0
    """Floor of the visible difference between any two points of a thinned front (fraction of
    the demonstration's extent, see :mod:`prefenvs.elmap.separation`); 0 = not thinned."""
    gripper_key_points: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    """The key points placed at gripper open/close events (a subset of ``key_points``), shape
    (g,); empty when the demonstration had no gripper channel."""
    _elastic_map: ElasticMap | None = field(default=None, init=False, repr=False, compare=False)
    _moved_map: tuple[np.ndarray, ElasticMap] | None = field(default=None, init=False,
                                                            repr=False, compare=False)

    def __post_init__(self) -> None:
        self.weights = np.asarray(self.weights, dtype=np.float64)
        self.objectives = np.asarray(self.objectives, dtype=np.float64)
        if self.weights.ndim != 2 or self.weights.shape[1] != len(WEIGHT_NAMES):
            raise ValueError(f"weights must have shape (M, 5), got {self.weights.shape}")
        if self.objectives.shape != (self.weights.shape[0], len(OBJECTIVE_NAMES)):
            raise ValueError(
                f"objectives must have shape ({self.weights.shape[0]}, 3), "
                f"got {self.objectives.shape}"
            )
        if len(self.weights) == 0:
            raise ValueError("a Pareto front needs at least one point")
        self.gripper_key_points = np.asarray(self.gripper_key_points, dtype=np.int64).ravel()
        if not np.isin(self.gripper_key_points, self.key_points).all():
            raise ValueError("gripper_key_points must be a subset of key_points")

    def __len__(self) -> int:
        return self.weights.shape[0]

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-objective (min, max) over the front, each shape (3,): the ideal and nadir."""
        return _min_max(self.objectives)

    def normalize(self, objective_values: np.ndarray) -> np.ndarray:
        """Map objective vectors into the front's preference space.

        Args:
            objective_values: shape (3,) or (P, 3).

        Returns:
            (f - min) / (max - min) per objective, same shape; an objective that is constant
            over the front maps to 0. Points off the front may fall outside [0, 1].
        """
        lo, hi = self.bounds
        span = hi - lo
        f = np.asarray(objective_values, dtype=np.float64)
        return np.divide(f - lo, span, out=np.zeros_like(f), where=span > 0)

    @property
    def preference(self) -> np.ndarray:
        """Preference-space coordinates, shape (M, 3), in the unit cube, lower is better."""
        return self.normalize(self.objectives)

    @property
    def elastic_map(self) -> ElasticMap:
        """The prepared demonstration (built on first use)."""
        if self._elastic_map is None:
            self._elastic_map = ElasticMap(self.demo, self.key_points)
        return self._elastic_map

    def elastic_map_at(self, targets: np.ndarray | None) -> ElasticMap:
        """The demonstration prepared with its key points held at ``targets``.

        Args:
            targets: shape (k, d), one position per key point (see
                :func:`prefenvs.elmap.generalize.generalization_targets`); ``None`` holds them
                at the demonstration (:attr:`elastic_map`).
        """
        if targets is None:
            return self.elastic_map
        t = np.asarray(targets, dtype=np.float64)
        cached = self._moved_map
        if cached is None or cached[0].shape != t.shape or not np.array_equal(cached[0], t):
            cached = (t.copy(), ElasticMap(self.demo, self.key_points, t))
            self._moved_map = cached
        return cached[1]

    def reproduction(self, i: int, targets: np.ndarray | None = None) -> np.ndarray:
        """Reproduction of front point ``i``, shape (n, d).

        Its key points are held at ``targets`` (shape (k, d); ``None``: at the demonstration).
        """
        if not -len(self) <= i < len(self):
            raise IndexError(f"front point {i} out of range for a front of {len(self)} points")
        return self.elastic_map_at(targets).reproduce(self.weights[i])

    def reproductions(self, indices: np.ndarray | list[int] | None = None,
                      targets: np.ndarray | None = None) -> np.ndarray:
        """Reproductions of several front points, shape (len(indices), n, d); None = all.

        ``targets`` (k, d) generalizes them: the same weights with the key points moved (a
        new start and end); ``None`` reproduces the demonstration's.
        """
        idx = np.arange(len(self)) if indices is None else np.asarray(indices, dtype=np.int64)
        return self.elastic_map_at(targets).reproduce_many(self.weights[idx])

    def hypervolume(self, ref_point: np.ndarray | None = None) -> float:
        """Hypervolume of the front in preference space (pymoo's ``HV`` indicator).

        Args:
            ref_point: shape (3,); default (1.1, 1.1, 1.1), just beyond the unit cube so that
                the extreme points contribute.

        Returns:
            Dominated volume, in [0, prod(ref_point)].
        """
        ref = np.full(3, 1.1) if ref_point is None else np.asarray(ref_point, dtype=np.float64)
        return float(HV(ref_point=ref)(self.preference))

    def extremes(self) -> dict[str, int]:
        """Index of the best front point per objective and of the knee (closest to origin)."""
        best = {name: int(np.argmin(self.objectives[:, j])) for j, name in
                enumerate(OBJECTIVE_NAMES)}
        best["knee"] = int(np.argmin(np.linalg.norm(self.preference, axis=1)))
        return best

    def save(self, path: str | Path) -> Path:
        """Write the front to a ``.npz`` file (suffix added when missing)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(
            path,
            format_version=FRONT_FORMAT_VERSION,
            demo=self.demo,
            key_points=self.key_points,
            weights=self.weights,
            objectives=self.objectives,
            algorithm=self.algorithm,
            seed=self.seed,
            n_evals=self.n_evals,
            min_separation=self.min_separation,
            gripper_key_points=self.gripper_key_points,
            objective_names=np.array(OBJECTIVE_NAMES),
        )
        return path

    @classmethod
    def load(cls, path: str | Path) -> ParetoFront:
        """Read a front written by :meth:`save` (``prefenvs front`` writes ``front.npz``).

        Raises:
            FileNotFoundError: no file at ``path``.
            ValueError: another format version, objectives other than
                :data:`~prefenvs.elmap.objectives.OBJECTIVE_NAMES` (files that record them),
                or an invalid front (:func:`check_front`), each naming the file.
        """
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no Pareto front file at {path}")
        with np.load(path, allow_pickle=False) as data:
            version = int(data["format_version"]) if "format_version" in data else -1
            if version != FRONT_FORMAT_VERSION:
                raise ValueError(
                    f"{path}: front format version {version}, expected {FRONT_FORMAT_VERSION}"
                )
            if "objective_names" in data:
                names = tuple(str(n) for n in data["objective_names"])
                if names != OBJECTIVE_NAMES:
                    raise ValueError(f"{path}: a front over the objectives {names}; this "
                                     f"version computes {OBJECTIVE_NAMES}")
            try:
                return check_front(cls._from_arrays(data))
            except (ValueError, KeyError) as err:
                raise ValueError(f"{path}: not a usable Pareto front: {err}") from None

    @classmethod
    def _from_arrays(cls, data) -> ParetoFront:
        return cls(
                demo=data["demo"],
                key_points=data["key_points"],
                weights=data["weights"],
                objectives=data["objectives"],
                algorithm=str(data["algorithm"]),
                seed=int(data["seed"]),
                n_evals=int(data["n_evals"]),
                min_separation=float(data["min_separation"]) if "min_separation" in data
                else 0.0,
                gripper_key_points=data["gripper_key_points"] if "gripper_key_points" in data
                else np.zeros(0, np.int64),
            )


def check_front(front: ParetoFront, demo: np.ndarray | None = None) -> ParetoFront:
    """Check that a front can be chosen in (and, given ``demo``, that it was built for it).

    Args:
        front: the front, e.g. :meth:`ParetoFront.load` of a ``front.npz``.
        demo: the demonstration it must belong to, shape (n, d); None checks only the front.

    Returns:
        ``front`` itself.

    Raises:
        ValueError: the demonstration, weights or objectives are not finite, the weights not
            positive, the key points outside the demonstration, or ``demo`` is another
            demonstration (another shape, or points that differ by more than 1e-9 of its
            extent), each naming what was found.
    """
    d = np.asarray(front.demo, dtype=np.float64)
    if d.ndim != 2 or d.shape[0] < 2:
        raise ValueError(f"the front's demonstration must have shape (n, d), got {d.shape}")
    for name, values in (("demonstration", d), ("weights", front.weights),
                         ("objectives", front.objectives)):
        bad = int(np.size(values) - np.isfinite(values).sum())
        if bad:
            raise ValueError(f"the front's {name} hold {bad} NaN or infinite values")
    if not (front.weights > 0).all():
        raise ValueError("the front's weights must all be > 0 (the solver scales them to max 1)")
    keys = np.asarray(front.key_points)
    if keys.size and not (keys.min() >= 0 and keys.max() < d.shape[0]):
        raise ValueError(f"the front's key points {keys.tolist()} lie outside its "
                         f"demonstration's {d.shape[0]} points")
    if demo is not None:
        x = np.asarray(demo, dtype=np.float64)
        if x.shape != d.shape:
            raise ValueError(f"the front was built for a demonstration of shape {d.shape}, "
                             f"this one has shape {x.shape}")
        extent = float(np.ptp(x, axis=0).max()) or 1.0
        off = float(np.abs(x - d).max())
        if off > 1e-9 * extent:
            raise ValueError(f"the front was built for another demonstration: its points "
                             f"differ from this one's by up to {off:.3g} (extent {extent:.3g})")
    return front


def make_algorithm(algorithm: str, pop_size: int):
    """A pymoo algorithm object for the meta-optimization.

    Args:
        algorithm: "nsga2" or "nsga3" (Das-Dennis reference directions for 3 objectives, as
            many as fit in ``pop_size``).
        pop_size: population size, >= 4.
    """
    if algorithm == "nsga2":
        return NSGA2(pop_size=pop_size)
    if algorithm == "nsga3":
        partitions = 1
        while (partitions + 2) * (partitions + 3) // 2 <= pop_size:
            partitions += 1  # largest Das-Dennis grid with at most pop_size directions
        ref_dirs = get_reference_directions("das-dennis", 3, n_partitions=partitions)
        return NSGA3(ref_dirs=ref_dirs, pop_size=pop_size)
    raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {algorithm!r}")


def pareto_front(
    demo: np.ndarray,
    n_evals: int = 1000,
    pop_size: int = 100,
    algorithm: str = "nsga2",
    seed: int = 0,
    *,
    key_points: np.ndarray | list[int] | None = None,
    log10_bounds: tuple[float, float] = (-6.0, 6.0),
    weight_scale: str = "log10",
    gripper_key_points: np.ndarray | list[int] | None = None,
    verbose: bool = False,
) -> ParetoFront:
    """Pareto front of elastic-map reproductions of a demonstration.

    Args:
        demo: demonstration, shape (n, d).
        n_evals: weight vectors to evaluate in total (termination), >= pop_size.
        pop_size: population size, >= 4; one whose estimated memory
            (:func:`prefenvs.elmap.budget.front_memory_bytes`) exceeds the available memory is
            refused before the search starts.
        algorithm: "nsga2" (default) or "nsga3".
        seed: random seed; the same seed gives the same front.
        key_points: constrained indices (k,); ``None`` = :func:`prefenvs.elmap.key_points`.
        log10_bounds: search box of log10 weights.
        weight_scale: ``"log10"`` (ours, default) or ``"linear"`` (the paper's [0, 1e10]), see
            :class:`ElmapProblem`.
        gripper_key_points: which of the key points are gripper events (figures mark them),
            shape (g,); ``None``: none.
        verbose: print pymoo's per-generation table.

    Returns:
        The non-dominated set of all evaluated weight vectors as a :class:`ParetoFront`.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {algorithm!r}")
    if int(pop_size) != pop_size or pop_size < 4:
        raise ValueError(f"pop_size must be an integer >= 4, got {pop_size}")
    if int(n_evals) != n_evals or n_evals < pop_size:
        raise ValueError(f"n_evals must be an integer >= pop_size ({pop_size}), got {n_evals}")
    emap = ElasticMap(demo, key_points)
    check_front_memory(int(pop_size), len(emap.demo))
    problem = ElmapProblem(emap, log10_bounds, weight_scale)
    minimize(
        problem,
        make_algorithm(algorithm, int(pop_size)),
        termination=("n_eval", int(n_evals)),
        seed=seed,
        verbose=verbose,
    )
    x = np.concatenate(problem.archive_x)
    f = np.concatenate(problem.archive_f)
    evaluated = len(x)
    x, first = np.unique(x, axis=0, return_index=True)
    f = f[first]
    nondominated = NonDominatedSorting().do(f, only_non_dominated_front=True)
    order = nondominated[np.lexsort(f[nondominated].T[::-1])]
    front = ParetoFront(
        demo=emap.demo,
        key_points=emap.key_points,
        weights=normalize_weights(10.0 ** x[order]),
        objectives=f[order],
        algorithm=algorithm,
        seed=seed,
        n_evals=evaluated,
        gripper_key_points=() if gripper_key_points is None else gripper_key_points,
    )
    front._elastic_map = emap
    return front
