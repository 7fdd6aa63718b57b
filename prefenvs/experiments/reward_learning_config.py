"""Kept for old imports; the module is :mod:`prefenvs.experiments.reward_learning.config` now.

``from prefenvs.experiments.reward_learning_config import ...`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.reward_learning.config``.
"""

from prefenvs.experiments.reward_learning.config import *  # noqa: F403
from prefenvs.experiments.reward_learning.config import (
    TEXT_TEACHERS,
    EpicSettings,
    FitCheck,
    Kind,
    RewardLearningConfig,
    RewardSettings,
    RewardTaskConfig,
)

__all__ = [
    "EpicSettings",
    "FitCheck",
    "Kind",
    "RewardLearningConfig",
    "RewardSettings",
    "RewardTaskConfig",
    "TEXT_TEACHERS",
]
