"""The elastic-map skill model: demonstration -> reproductions -> Pareto front.

Public names (stable): :func:`load_demonstration`, :func:`key_points`, :func:`reproduce`,
:func:`objectives`, :func:`pareto_front` and :class:`ParetoFront`; generalization to a new
start and end with :func:`generalization_targets` and ``ParetoFront.reproductions(targets=)``;
gripper channels with :func:`load_gripper` and :func:`resample_signal`.
"""

from prefenvs.elmap.demos import (
    count_demonstrations,
    load_demonstration,
    load_demonstration_and_gripper,
    load_gripper,
    resample,
    resample_signal,
    validate_demonstration,
)
from prefenvs.elmap.front import ElmapProblem, ParetoFront, check_front, pareto_front
from prefenvs.elmap.generalize import generalization_targets
from prefenvs.elmap.keypoints import gripper_events, key_points
from prefenvs.elmap.objectives import (
    OBJECTIVE_NAMES,
    angular_distance,
    objectives,
    spatial_sse,
    total_jerk,
)
from prefenvs.elmap.solver import WEIGHT_NAMES, ElasticMap, normalize_weights, reproduce
from prefenvs.elmap.synthetic import SYNTHETIC_DEMOS, synthetic_demo

__all__ = [
    "OBJECTIVE_NAMES",
    "SYNTHETIC_DEMOS",
    "WEIGHT_NAMES",
    "ElasticMap",
    "ElmapProblem",
    "ParetoFront",
    "angular_distance",
    "check_front",
    "count_demonstrations",
    "generalization_targets",
    "gripper_events",
    "key_points",
    "load_demonstration",
    "load_demonstration_and_gripper",
    "load_gripper",
    "normalize_weights",
    "objectives",
    "pareto_front",
    "reproduce",
    "resample",
    "resample_signal",
    "spatial_sse",
    "synthetic_demo",
    "total_jerk",
    "validate_demonstration",
]
