"""Segment pools from episodes of any length (prefenvs.experiments.common.segment_pools)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from prefenvs.experiments.common import segment_pools
from prefenvs.experiments.common.segment_pools import _rollouts


class _ShortThenLong(gym.Env):
    """Episodes alternate between 3 steps (shorter than a segment) and 12 steps.

    ``lengths`` overrides the cycle; the observation is the step count within the episode.
    """

    observation_space = gym.spaces.Box(-np.inf, np.inf, (1,))
    action_space = gym.spaces.Box(-1.0, 1.0, (2,))

    def __init__(self, lengths: tuple[int, ...] = (3, 12)) -> None:
        self.lengths, self.episode, self.t, self.length = lengths, -1, 0, 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.episode += 1
        self.t, self.length = 0, self.lengths[self.episode % len(self.lengths)]
        return np.array([0.0]), {}

    def step(self, action):
        self.t += 1
        obs = np.array([float(self.t)])
        return obs, 1.0, self.t >= self.length, False, {"vector_reward": np.array([1.0, 0.0])}


def _random(env):
    return lambda obs: env.action_space.sample()


def test_episodes_shorter_than_a_segment_give_no_segment_and_do_not_break_the_pool():
    env = _ShortThenLong()
    out = _rollouts(env, _random(env), n_segments=5, T=5, seeds=np.random.SeedSequence(0))
    # every 12-step episode gives two 5-step windows, the 3-step ones none
    assert out["obs"].shape == (5, 5, 1) and out["actions"].shape == (5, 5, 2)
    assert out["vector_rewards"].shape == (5, 5, 2) and out["rewards"].shape == (5, 5)
    # the windows start at the episodes' first steps: obs counts 0..4, then 5..9
    np.testing.assert_array_equal(out["obs"][:2, :, 0], [[0, 1, 2, 3, 4], [5, 6, 7, 8, 9]])
    assert env.episode == 5  # episodes 0, 2, 4 were too short; 1, 3, 5 gave 2 + 2 + 1


def test_a_behaviour_whose_episodes_never_last_a_segment_is_refused(monkeypatch):
    monkeypatch.setattr(segment_pools, "MAX_SHORT_EPISODES", 7)
    env = _ShortThenLong(lengths=(3,))
    with pytest.raises(RuntimeError, match="7 episodes in a row ended before segment_len 5"):
        _rollouts(env, _random(env), n_segments=2, T=5, seeds=np.random.SeedSequence(0))
