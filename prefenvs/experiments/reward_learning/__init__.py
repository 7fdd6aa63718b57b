"""The ``reward_learning`` kind: reward quality of every feedback kind and teacher.

- :mod:`.config`: the config; :mod:`.pools`: the segment pools; :mod:`.cells`: one fit per
  cell; :mod:`.runner`: the run folder; :mod:`.report`: tests, table and figure;
  :mod:`.replication`: a primary run against its replication.
"""

from __future__ import annotations

from prefenvs.experiments.registry import register_experiment
from prefenvs.experiments.reward_learning.cells import (
    ladder,
    pair_accuracy,
)
from prefenvs.experiments.reward_learning.config import (
    FitCheck,
    RewardLearningConfig,
    RewardSettings,
    RewardTaskConfig,
)
from prefenvs.experiments.reward_learning.report import (
    METRICS,
)
from prefenvs.experiments.reward_learning.runner import (
    LOOK_FAMILY,
    TEST_KEYS,
    run_reward_learning,
    run_tests,
)

__all__ = [
    "FitCheck",
    "ladder",
    "LOOK_FAMILY",
    "METRICS",
    "pair_accuracy",
    "RewardLearningConfig",
    "RewardSettings",
    "RewardTaskConfig",
    "run_reward_learning",
    "run_tests",
    "TEST_KEYS",
]


register_experiment(
    "reward_learning", RewardLearningConfig, run_reward_learning,  # type: ignore[arg-type]
    "reward quality (held-out pair accuracy, Spearman, EPIC) of every feedback kind and teacher",
    resumable=True, metrics=METRICS,
)
