"""Reward-model inputs of SB3 replay-buffer slots, and relabelling a buffer with a reward."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from stable_baselines3.common.buffers import ReplayBuffer

__all__ = ["relabel_replay_buffer", "replay_inputs"]


def replay_inputs(buffer: ReplayBuffer, start: int = 0, stop: int | None = None) -> np.ndarray:
    """Reward-model input rows (flattened observation, then action) of buffer slots.

    Args:
        buffer: an SB3 replay buffer with array observations.
        start: first slot (row of ``buffer.observations``).
        stop: one past the last slot; None for the filled size.

    Returns:
        Shape (stop - start, n_envs, obs_dim + act_dim), float32.
    """
    stop = buffer.size() if stop is None else stop
    obs = buffer.observations[start:stop]
    obs = obs.reshape(obs.shape[0], obs.shape[1], -1)
    act = buffer.actions[start:stop].reshape(obs.shape[0], obs.shape[1], -1)
    return np.concatenate([obs, act], axis=-1).astype(np.float32, copy=False)


def relabel_replay_buffer(
    buffer: ReplayBuffer,
    reward_fn: Callable[[np.ndarray], np.ndarray],
    *,
    chunk_size: int = 16384,
) -> int:
    """Overwrite every stored reward with ``reward_fn`` of its (observation, action) row.

    Args:
        buffer: an SB3 replay buffer with array observations.
        reward_fn: maps rows of shape (N, obs_dim + act_dim) to rewards of shape (N,), e.g.
            :meth:`RewardEnsemble.predict`.
        chunk_size: buffer slots per call of ``reward_fn``.

    Returns:
        The number of slots relabelled (times ``n_envs`` transitions each).
    """
    size = buffer.size()
    for start in range(0, size, chunk_size):
        stop = min(size, start + chunk_size)
        rows = replay_inputs(buffer, start, stop)
        rewards = np.asarray(reward_fn(rows.reshape(-1, rows.shape[-1])), dtype=np.float32)
        buffer.rewards[start:stop] = rewards.reshape(stop - start, -1)
    return size
