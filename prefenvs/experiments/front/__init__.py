"""The ``front`` kind: the elastic-map Pareto front of one demonstration.

- :mod:`.config`: :class:`FrontConfig` (demonstration, key points, optimizer, reuses);
- :mod:`.runner`: :func:`run_front_experiment` (front, figures, summary).
"""

from __future__ import annotations

from pathlib import Path

from prefenvs.experiments.common.demos import (
    load_demo_and_gripper,
    load_demo_source,
)
from prefenvs.experiments.front.config import (
    FrontConfig,
)
from prefenvs.experiments.front.runner import (
    FrontRun,
    run_front_experiment,
)
from prefenvs.experiments.registry import register_experiment

__all__ = [
    "FrontConfig",
    "FrontRun",
    "load_demo_and_gripper",
    "load_demo_source",
    "run_front_experiment",
]


def _run_front_config(config: FrontConfig, out_dir: Path, verbose: int) -> Path:
    return run_front_experiment(config, out_dir, verbose=verbose).out_dir


register_experiment(
    "front", FrontConfig, _run_front_config,
    "elastic-map Pareto front of one demonstration (figures, summary)",
    metrics=tuple(f"elmap/{k}" for k in ("n_points", "dims", "n_key_points", "n_evals",
                                         "front_size", "hypervolume", "seconds")),
)
