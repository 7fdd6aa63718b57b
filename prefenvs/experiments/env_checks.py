"""Which gymnasium envs each learner can train on, checked before a run starts.

- PEBBLE (SAC underneath) needs a ``Box`` action space; any registered id with one runs
  (``learner: prefppo``, PPO underneath, also takes discrete actions). An
  env with a vector reward (MO-Gymnasium's ``mo-*`` ids, the ``prefenvs/MO-*`` ids) is
  scalarized ``w·r`` for PEBBLE's scripted teacher and evaluation: ``reward_weights``, by
  default all ones (the sum of the objectives; MO-Gymnasium gives no scalarization of its own).
- MOSAIC needs a vector reward (``env.unwrapped.reward_space`` of shape (k,)), with any action
  space its SAC accepts (``Box``).

Other envs get a :class:`~oracles.errors.ConfigError` (a ValueError) naming the env, its space
and what would run it.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any

import numpy as np

from oracles.errors import ConfigError

__all__ = ["check_box_actions", "make_scalar_env", "register_env_ids", "reward_shape"]


def register_env_ids(imports: Sequence[str] = ()) -> None:
    """Register the ids a config may name: prefenvs', MO-Gymnasium's and ``imports``'."""
    import prefenvs  # noqa: F401  (registers the prefenvs/ ids)

    try:
        import mo_gymnasium  # noqa: F401  (registers the mo-* ids)
    except ImportError:  # an install without it: its ids are simply unknown
        pass
    for module in imports:
        importlib.import_module(module)


def reward_shape(env: Any) -> tuple[int, ...]:
    """The reward's shape: () for a scalar reward, (k,) for a vector (``reward_space``)."""
    space = getattr(env.unwrapped, "reward_space", None)
    return () if space is None else tuple(space.shape)


def check_box_actions(env: Any, env_id: str, learner: str = "PEBBLE",
                      alternative: str = "") -> None:
    """Raise ConfigError unless ``env`` has a ``gymnasium.spaces.Box`` action space.

    ``alternative``: text naming a learner that does take the env's space, appended to the
    message (e.g. "; for discrete actions use learner: prefppo").
    """
    from gymnasium import spaces

    space = env.action_space
    if not isinstance(space, spaces.Box):
        hint = alternative
        raise ConfigError(
            f"env_id {env_id!r} has action space {space}; {learner} (SAC underneath) needs "
            f"continuous actions, a gymnasium Box space{hint}")


def make_scalar_env(env_id: str, env_kwargs: dict[str, Any],
                    reward_weights: Sequence[float] | None = None) -> Any:
    """``gymnasium.make(env_id, **env_kwargs)`` with a scalar reward.

    A vector-reward env (reward shape (k,)) is made without the passive env checker (which
    expects a float reward, as ``mo_gymnasium.make`` does) and wrapped in MO-Gymnasium's
    ``LinearReward``: reward ``w·r`` with ``w = reward_weights`` (default all ones), ``r`` in
    ``info["vector_reward"]``.

    Raises:
        ConfigError: ``reward_weights`` given for a scalar-reward env, or of the wrong length.
    """
    import gymnasium as gym

    env = gym.make(env_id, **env_kwargs)
    shape = reward_shape(env)
    if not shape:
        if reward_weights is not None:
            env.close()
            raise ConfigError(f"reward_weights {list(reward_weights)} given, but env_id "
                             f"{env_id!r} has a scalar reward")
        return env
    env.close()
    from mo_gymnasium.wrappers import LinearReward

    w = np.ones(shape) if reward_weights is None else np.asarray(reward_weights, float)
    if w.shape != shape:
        raise ConfigError(f"reward_weights must have the reward's shape {shape} ({env_id}), "
                         f"got {len(w)} values")
    env = gym.make(env_id, **{"disable_env_checker": True, **env_kwargs})
    return LinearReward(env, weight=w)
