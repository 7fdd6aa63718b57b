"""CartPole with a fixed horizon: the task's reward without its termination signal.

Learning a reward from comparisons of fixed-length segments cannot work on CartPole-v1 as it
is: every step inside an episode is rewarded 1, so every segment returns its length and no
comparison says anything; the task lives in the termination. Christiano et al. (2017, App. A)
and imitation's ``seals`` environments remove such variable-length episodes for preference
learning; this env does the same for CartPole-v1: episodes always last ``max_episode_steps``
(500) steps, a step is rewarded 1 when it starts inside CartPole-v1's termination bounds, and
the state that leaves them is absorbing (reward 0 ever after). A policy's return here is its
CartPole-v1 return; learners trained here are evaluated on CartPole-v1 itself.

Two registered ids:

- ``prefenvs/CartPoleAbsorbing-v0`` (``absorbing_steps=25``, the one to learn on): the
  absorbing state lasts 25 steps (one segment of PrefPPO's CartPole config), then the episode
  is truncated, never terminated, so a learner that bootstraps truncations (SB3 does) values
  the absorbing state as lasting for ever while a falling policy does not spend its 500 steps
  where no action matters;
- ``prefenvs/CartPoleFixedHorizon-v0`` (``absorbing_steps=None``): the absorbing state until
  step 500, the fixed horizon of Christiano et al. (2017) and imitation's ``seals``. Measured in
  ``docs/prefppo.md``: PPO on its *true* reward does not learn within 50000 steps (0 of 3 seeds
  above 450), since about 97 % of a falling policy's steps are absorbing.
"""

from __future__ import annotations

import numbers
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.classic_control.cartpole import CartPoleEnv

from prefenvs.envs.actions import discrete_action, reset_options

__all__ = ["FixedHorizonCartPole"]

RESET_OPTIONS = ("low", "high")
"""The keys ``FixedHorizonCartPole.reset(options=...)`` takes: CartPole-v1's bounds of the
uniform draw of each state variable (defaults -0.05 and 0.05)."""


class FixedHorizonCartPole(gym.Wrapper):
    """CartPole-v1 for preference learning: fixed-length episodes, no termination signal.

    Its dynamics, observations and actions are CartPole-v1's; episodes always last 500 steps
    (the registered ``max_episode_steps``). A step's reward is 1 when it starts inside
    CartPole-v1's termination bounds (|x| <= 2.4, |theta| <= 12 degrees), as CartPole-v1
    rewards every step up to and including the one that leaves them; the state that left them
    is absorbing (the observation stays, every later step is rewarded 0), so the return is
    CartPole-v1's and the observations stay where CartPole-v1 has them.
    So fixed-length segments tell a balancing policy from a falling one (on CartPole-v1 every
    segment returns its length). This is
    Christiano et al. (2017)'s and imitation's ``seals`` treatment of variable-length episodes.

    Actions are CartPole-v1's, Discrete(2) (0 push left, 1 push right); anything else (a bool,
    a float, complex, NaN, 2, text, an array of shape (1,)) raises ValueError, also in the
    absorbing state and under ``python -O`` (CartPole-v1 checks with ``assert``). ``reset``
    takes CartPole-v1's options ``low`` and ``high`` (:data:`RESET_OPTIONS`) and refuses others.

    Args:
        render_mode: as :class:`gymnasium.envs.classic_control.cartpole.CartPoleEnv`.
        absorbing_steps: None (default) keeps the absorbing state until the horizon; an int
            ``k >= 1`` truncates the episode (``truncated=True``, never ``terminated``) after
            ``k`` steps in the absorbing state, so a falling policy does not spend most of
            its 500 steps where no action matters. Learners that bootstrap truncated episodes
            (SB3 does, from ``terminal_observation``) then value the absorbing state as if it
            lasted for ever, so the task is unchanged; see :data:`ABSORBING_STEPS`.

    Raises:
        ValueError: if ``absorbing_steps`` is not None or an int >= 1.
    """

    def __init__(self, render_mode: str | None = None, absorbing_steps: int | None = None):
        if absorbing_steps is not None and (isinstance(absorbing_steps, bool) or not isinstance(
                absorbing_steps, numbers.Integral) or absorbing_steps < 1):
            raise ValueError(f"absorbing_steps must be None or an int >= 1, got "
                             f"{absorbing_steps!r}")
        super().__init__(CartPoleEnv(render_mode=render_mode))
        self.base: CartPoleEnv = self.env.unwrapped  # type: ignore[assignment]
        self.absorbing_steps = None if absorbing_steps is None else int(absorbing_steps)
        self._absorbed = 0
        self._was_inside: bool | None = None  # None until the first reset

    def _inside(self, obs: np.ndarray) -> bool:
        x, _, theta, _ = (float(v) for v in obs)
        return abs(x) <= self.base.x_threshold and abs(theta) <= self.base.theta_threshold_radians

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """CartPole-v1's reset.

        Args:
            seed: as :meth:`gymnasium.Env.reset`.
            options: None, or a dict with CartPole-v1's ``low`` and ``high`` (finite real
                numbers, ``low <= high``): the state is drawn uniformly from [low, high].

        Raises:
            ValueError: ``options`` is not a dict, holds another key, or a bound that is not a
                finite real number (``low > high``: CartPole-v1's ValueError).
        """
        opts = reset_options(options, RESET_OPTIONS, "FixedHorizonCartPole")
        for key, value in opts.items():
            if (isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real)
                    or not np.isfinite(value)):
                raise ValueError(f"FixedHorizonCartPole: options[{key!r}] must be a finite real "
                                 f"number, got {value!r}")
        obs, info = self.env.reset(seed=seed, options=opts or None)
        self._was_inside = self._inside(obs)
        self._frozen = np.array(obs, copy=True)
        self._absorbed = 0
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """CartPole-v1's step, never terminated, rewarded 1 if it started inside the bounds.

        Once outside, the state is absorbing: the observation stays the one that left the
        bounds and every step is rewarded 0.

        Raises:
            ValueError: ``action`` is not 0 or 1 (an integer, not a bool), in every state.
            RuntimeError: before the first :meth:`reset`.
        """
        action = discrete_action(action, 2, "FixedHorizonCartPole")
        if self._was_inside is None:
            raise RuntimeError("FixedHorizonCartPole: call reset() before step()")
        if not self._was_inside:
            self._absorbed += 1
            cut = self.absorbing_steps is not None and self._absorbed >= self.absorbing_steps
            return self._frozen.copy(), 0.0, False, cut, {}
        obs, _, _, truncated, info = self.env.step(action)
        self.base.steps_beyond_terminated = None  # no "step after termination" warning
        self._was_inside = self._inside(obs)
        self._frozen = np.array(obs, copy=True)
        return obs, 1.0, False, truncated, info
