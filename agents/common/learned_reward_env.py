"""A VecEnv wrapper that hands an on-policy learner a learned reward instead of the true one.

:class:`LearnedRewardVecEnv` sits outermost around the learner's VecEnv. Every step it shows the
transition (observation the action was taken in, the action the env received, next
observation, true reward, dones, infos) to an ``observe`` function, which stores it where a
teacher may see the true reward and returns the reward the learner gets instead. So SB3's own
``collect_rollouts`` fills the rollout buffer with the returned rewards (plus its usual
bootstrap of truncated episodes), never with the environment's.

Monitor wrappers beneath it still record the true episode returns (SB3's
``rollout/ep_rew_mean``), which are shown to the user, never to the learner.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

__all__ = ["LearnedRewardVecEnv", "Observe", "flat_actions"]

Observe = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, list], np.ndarray]
"""(obs (n_envs, ``*obs_shape``), actions as the env got them, next obs, true rewards (n_envs,),
dones (n_envs,), infos) -> rewards the learner gets, shape (n_envs,)."""


def flat_actions(space: spaces.Space, actions: np.ndarray, n: int) -> np.ndarray:
    """Actions of ``n`` envs as float rows of the reward model, shape (n, flatdim(space)).

    A :class:`~gymnasium.spaces.Discrete` action becomes its one-hot vector, a
    :class:`~gymnasium.spaces.MultiDiscrete` one the concatenation of one-hot vectors (both as
    :func:`gymnasium.spaces.flatten` does); Box and MultiBinary actions are flattened.

    Raises:
        ValueError: for a space that :func:`gymnasium.spaces.flatten` cannot flatten to a
            fixed size (Dict and Tuple spaces of those work; Text, Graph, Sequence do not).
    """
    actions = np.asarray(actions)
    if isinstance(space, spaces.Discrete):
        idx = actions.reshape(n).astype(np.int64) - int(space.start)
        return np.eye(int(space.n), dtype=np.float32)[idx]
    if isinstance(space, (spaces.Box, spaces.MultiBinary)):
        return actions.reshape(n, -1).astype(np.float32)
    try:
        dim = spaces.flatdim(space)
    except ValueError as err:
        raise ValueError(f"action space {space} has no fixed-size flat form: {err}") from err
    rows = np.stack([spaces.flatten(space, a) for a in actions[:n]]).astype(np.float32)
    return rows.reshape(n, dim)


class LearnedRewardVecEnv(VecEnvWrapper):
    """Steps ``venv`` and replaces its rewards by ``observe``'s (see the module docs).

    Args:
        venv: the learner's VecEnv (Monitor-wrapped envs, possibly under VecNormalize).
        observe: see :data:`Observe`.
    """

    def __init__(self, venv: VecEnv, observe: Observe):
        super().__init__(venv)
        self.observe = observe
        """Stores a transition and gives the learner's reward."""
        self._obs: np.ndarray | None = None
        self._actions: np.ndarray | None = None

    def __getstate__(self) -> dict:
        """Pickle without ``observe`` and ``class_attributes``.

        ``observe`` is a learner's method (the learner attaches it again); VecEnvWrapper's
        ``class_attributes`` hold its class's members, ABC internals included, which do not
        pickle (rebuilt on unpickling).
        """
        state = self.__dict__.copy()
        state["observe"] = None
        state.pop("class_attributes", None)
        return state

    def __setstate__(self, state: dict) -> None:
        """Unpickle; ``class_attributes`` as VecEnvWrapper's ``__init__`` makes it."""
        self.__dict__.update(state)
        self.class_attributes = dict(inspect.getmembers(self.__class__))

    def reset(self) -> VecEnvObs:
        """Reset ``venv``; its observations are the next step's (s of (s, a))."""
        obs = self.venv.reset()
        self._obs = np.asarray(obs)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Step ``venv`` with ``actions`` (kept for ``observe``)."""
        self._actions = np.asarray(actions)
        self.venv.step_async(actions)

    def step_wait(self) -> VecEnvStepReturn:
        """``venv``'s step with ``observe``'s rewards in place of the true ones."""
        obs, true_rewards, dones, infos = self.venv.step_wait()
        if self._obs is None or self._actions is None:
            raise RuntimeError("LearnedRewardVecEnv.step_wait before reset() and step_async()")
        rewards = np.asarray(
            self.observe(self._obs, self._actions, np.asarray(obs), np.asarray(true_rewards),
                         np.asarray(dones), infos), dtype=np.float32).reshape(self.num_envs)
        self._obs = np.asarray(obs)
        return obs, rewards, dones, infos
