"""The ``reward_learning`` kind's segment pools: :mod:`prefenvs.experiments.common.segment_pools`.

The module moved to ``common/`` (the ``mosaic_rewards`` kind uses the same pools); its names
stay importable from here.
"""

from prefenvs.experiments.common.segment_pools import *  # noqa: F403
from prefenvs.experiments.common.segment_pools import (
    POOL_KEYS,
    TRANSITION_REWARDS,
    BehaviourConfig,
    PoolSettings,
    load_pool,
    make_env,
    make_pool,
    pool_key,
    task_pools,
    transition_reward,
)

__all__ = ["BehaviourConfig", "POOL_KEYS", "PoolSettings", "TRANSITION_REWARDS", "load_pool",
           "make_env", "make_pool", "pool_key", "task_pools", "transition_reward"]
