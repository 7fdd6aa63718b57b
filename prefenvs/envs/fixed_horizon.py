"""CartPole with a fixed horizon: the task's reward without its termination signal.

Learning a reward from comparisons of fixed-length segments cannot work on CartPole-v1 as it
is: every step inside an episode is rewarded 1, so every segment returns its length and no
comparison says anything; the task lives in the termination. Christiano et al. (2017, App. A)
and imitation's ``seals`` environments remove such variable-length episodes for preference
learning; this env does the same for CartPole-v1: episodes always last ``max_episode_steps``
(500) steps, the physics goes on after the pole falls, and the reward of a step is 1 while the
state is inside CartPole-v1's termination bounds (|x| <= 2.4, |theta| <= 12 degrees) and 0
outside. A policy's return here is at least its CartPole-v1 return (a fall that recovers counts
again); learners trained here are evaluated on CartPole-v1 itself.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.classic_control.cartpole import CartPoleEnv

__all__ = ["FixedHorizonCartPole"]


class FixedHorizonCartPole(gym.Wrapper):
    """CartPole-v1's dynamics and observations, never terminating (see the module docs).

    Args:
        render_mode: as :class:`gymnasium.envs.classic_control.cartpole.CartPoleEnv`.
    """

    def __init__(self, render_mode: str | None = None):
        super().__init__(CartPoleEnv(render_mode=render_mode))
        self.base: CartPoleEnv = self.env.unwrapped  # type: ignore[assignment]

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, _, _, truncated, info = self.env.step(action)
        self.base.steps_beyond_terminated = None  # no "step after termination" warning
        x, _, theta, _ = (float(v) for v in obs)
        inside = abs(x) <= self.base.x_threshold and abs(theta) <= self.base.theta_threshold_radians
        return obs, float(inside), False, truncated, info
