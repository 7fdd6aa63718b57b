"""Kept for old imports; the module is :mod:`prefenvs.experiments.common.segment_pools` now.

``from prefenvs.experiments.segment_pools import ...`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.common.segment_pools``.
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
    transition_reward,
)

__all__ = [
    "BehaviourConfig",
    "load_pool",
    "make_env",
    "make_pool",
    "pool_key",
    "POOL_KEYS",
    "PoolSettings",
    "transition_reward",
    "TRANSITION_REWARDS",
]
