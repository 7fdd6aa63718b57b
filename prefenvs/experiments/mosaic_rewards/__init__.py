"""The ``mosaic_rewards`` kind: MOSAIC's per-objective rewards against one from preferences.

Tier 1 of MOSAIC's own question (issue 37), before any policy: on fixed segment pools (made as
the reward-learning ladder makes them, :mod:`prefenvs.experiments.common.segment_pools`) every
condition of :data:`~.config.CONDITIONS` is fitted on the same answers of
:class:`oracles.MultiObjectiveTeacher` (MOSAIC's conditions by :class:`agents.MOSAIC`'s own
feedback steps, :mod:`.cells`) and scored against w·r on the held-out pool (Spearman, pair
accuracy; the angle between Ω_w and |w|); :mod:`.report` tests every contrast paired by seed.

- :mod:`.config`: the config; :mod:`.cells`: one (task, teacher, seed); :mod:`.runner`: the
  run folder and the replication; :mod:`.report`: tests, table, conclusions, claims.
"""

from __future__ import annotations

from prefenvs.experiments.mosaic_rewards.cells import (
    CombinedReward,
    PoolEnv,
    fit_cell,
    importance,
    omega_angle,
)
from prefenvs.experiments.mosaic_rewards.config import (
    CONDITIONS,
    CONTRASTS,
    METRICS,
    MosaicRewardsConfig,
    MosaicTaskConfig,
)
from prefenvs.experiments.mosaic_rewards.report import mosaic_rewards_table, paired_tests
from prefenvs.experiments.mosaic_rewards.runner import run_mosaic_rewards
from prefenvs.experiments.registry import register_experiment

__all__ = ["CONDITIONS", "CONTRASTS", "CombinedReward", "METRICS", "MosaicRewardsConfig",
           "MosaicTaskConfig", "PoolEnv", "fit_cell", "importance", "mosaic_rewards_table",
           "omega_angle", "paired_tests", "run_mosaic_rewards"]

register_experiment(
    "mosaic_rewards", MosaicRewardsConfig, run_mosaic_rewards,  # type: ignore[arg-type]
    "MOSAIC's per-objective rewards vs one reward from preferences, on fixed segment pools",
    metrics=METRICS,
)
