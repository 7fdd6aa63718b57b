"""Kept for old imports; the module is :mod:`prefenvs.experiments.common.prefppo_runs` now.

``from prefenvs.experiments.prefppo_runs import ...`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.common.prefppo_runs``.
"""

from prefenvs.experiments.common.prefppo_runs import *  # noqa: F403
from prefenvs.experiments.common.prefppo_runs import (
    SAC_ONLY_SETTINGS,
    make_vec,
    ppo_kwargs,
    prefppo_builder,
    train_ppo_baseline,
)

__all__ = [
    "make_vec",
    "ppo_kwargs",
    "prefppo_builder",
    "SAC_ONLY_SETTINGS",
    "train_ppo_baseline",
]
