"""Fixtures of the PEBBLE tests: an env and PEBBLE arguments small enough for a unit test.

The one-thread fixture they share with tests/agents/common is in tests/agents/conftest.py.
"""

import gymnasium as gym
import pytest


@pytest.fixture
def env():
    return gym.make("Pendulum-v1")


@pytest.fixture
def tiny():
    """PEBBLE arguments small enough for a unit test (a few seconds for 500 steps)."""
    return dict(
        learning_starts=100,
        unsup_steps=100,
        num_interact=150,
        reward_batch=10,
        max_feedback=30,
        segment_len=20,
        large_batch=4,
        reward_hidden=(16, 16),
        reward_max_epochs=20,
        batch_size=32,
        policy_kwargs=dict(net_arch=[16, 16]),
        seed=0,
    )
