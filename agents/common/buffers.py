"""Segments for preference queries: buffer with true rewards apart, sampling, labelled pairs.

A replay buffer that keeps true rewards apart, segment sampling within episodes, and the growing
set of labelled pairs.

The learner's replay buffer never holds the environment's reward: :class:`TrueRewardReplayBuffer`
stores it in a separate array (:attr:`TrueRewardReplayBuffer.true_rewards`) that only a simulated
teacher may be shown, and writes into ``rewards`` whatever its reward hook predicts.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize

__all__ = [
    "TrueRewardReplayBuffer",
    "SegmentPairs",
    "sample_segment_pairs",
    "recent_episode_mask",
    "PreferenceDataset",
]

RewardHook = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""(obs (n_envs, *obs_shape), action (n_envs, act_dim)) -> reward (n_envs,)."""
SampleHook = Callable[[ReplayBufferSamples], th.Tensor]
"""A sampled batch -> rewards to train on instead of the stored ones, shape (B, 1)."""


class TrueRewardReplayBuffer(ReplayBuffer):
    """SB3 replay buffer whose ``rewards`` are predicted; true rewards are kept apart.

    Besides SB3's arrays it holds ``true_rewards`` and ``episode_ids`` (both shape
    (buffer_size, n_envs)) and the true returns and lengths of recently finished episodes.
    Two hooks, which are not pickled, let the learner decide what the agent sees:

    - :attr:`reward_hook` gives the reward stored for a new transition (0 while it is None);
    - :attr:`sample_hook`, when set, replaces the rewards of sampled batches (PEBBLE's
      intrinsic reward during pre-training).

    Arguments are those of :class:`stable_baselines3.common.buffers.ReplayBuffer`, plus
    ``episode_window`` (default 10), the number of finished episodes whose statistics are kept.
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        episode_window: int = 10,
    ):
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=optimize_memory_usage,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.true_rewards = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)
        """Environment rewards, shape (buffer_size, n_envs); for simulated teachers only."""
        self.episode_ids = np.zeros((self.buffer_size, self.n_envs), dtype=np.int64)
        """Id of the episode each transition belongs to (increasing in time), same shape."""
        self._next_episode = np.arange(self.n_envs, dtype=np.int64)
        self._running_return = np.zeros(self.n_envs)
        self._running_length = np.zeros(self.n_envs, dtype=np.int64)
        self.episode_returns: deque[float] = deque(maxlen=episode_window)
        """True returns of the most recent finished episodes."""
        self.episode_lengths: deque[int] = deque(maxlen=episode_window)
        """Lengths (steps) of the most recent finished episodes."""
        self.reward_hook: RewardHook | None = None
        """Reward stored for new transitions; None stores 0."""
        self.sample_hook: SampleHook | None = None
        """Replaces sampled rewards when set."""

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["reward_hook"] = None
        state["sample_hook"] = None
        return state

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """Store a transition: ``reward`` (the true one) goes to :attr:`true_rewards` only."""
        pos = self.pos
        true = np.asarray(reward, dtype=np.float32).reshape(self.n_envs)
        self.true_rewards[pos] = true
        self.episode_ids[pos] = self._next_episode
        if self.reward_hook is None:
            stored = np.zeros(self.n_envs, dtype=np.float32)
        else:
            stored = np.asarray(
                self.reward_hook(np.asarray(obs), np.asarray(action).reshape(self.n_envs, -1)),
                dtype=np.float32,
            ).reshape(self.n_envs)
        super().add(obs, next_obs, action, stored, done, infos)
        self._running_return += true
        self._running_length += 1
        for i in np.flatnonzero(np.asarray(done).reshape(self.n_envs)):
            self.episode_returns.append(float(self._running_return[i]))
            self.episode_lengths.append(int(self._running_length[i]))
            self._running_return[i] = 0.0
            self._running_length[i] = 0
            self._next_episode[i] = self._next_episode.max() + 1

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> ReplayBufferSamples:
        """Sample as SB3 does; rewards come from :attr:`sample_hook` when it is set."""
        batch = super().sample(batch_size, env=env)
        if self.sample_hook is not None:
            batch = batch._replace(rewards=self.sample_hook(batch).reshape(-1, 1))
        return batch

    def chronological(self) -> np.ndarray:
        """Filled slots from oldest to newest, shape (size,)."""
        if self.full:
            return (np.arange(self.buffer_size) + self.pos) % self.buffer_size
        return np.arange(self.pos)

    def flat_observations(self) -> np.ndarray:
        """Filled observations flattened, shape (size * n_envs, obs_dim) (a view when possible)."""
        obs = self.observations[: self.size()]
        return obs.reshape(-1, int(np.prod(obs.shape[2:])))


@dataclass(frozen=True)
class SegmentPairs:
    """N pairs of segments cut from a buffer, with the true rewards kept beside them."""

    seg0: np.ndarray
    """First segments, shape (N, T, D), rows = (flattened observation, action)."""
    seg1: np.ndarray
    """Second segments, shape (N, T, D)."""
    true0: np.ndarray
    """True per-step rewards of the first segments, shape (N, T)."""
    true1: np.ndarray
    """True per-step rewards of the second segments, shape (N, T)."""
    slots: np.ndarray | None = None
    """Buffer slot of every step, shape (2, N, T) (first segments, then second); None when the
    pairs did not come from a buffer."""
    envs: np.ndarray | None = None
    """Env column of every step, shape (2, N, T), so ``buffer.x[slots, envs]`` reads any
    per-transition array of the buffer along the segments."""

    def __len__(self) -> int:
        return self.seg0.shape[0]

    def features(self, idx: np.ndarray | slice = slice(None)) -> np.ndarray:
        """Both segments of each pair flattened side by side, shape (n, 2 T D) (k-center)."""
        a, b = self.seg0[idx], self.seg1[idx]
        return np.concatenate([a.reshape(len(a), -1), b.reshape(len(b), -1)], axis=1)


def recent_episode_mask(buffer: TrueRewardReplayBuffer, episodes: int) -> np.ndarray:
    """Which filled transitions belong to the ``episodes`` most recent finished episodes.

    B-Pref's reward model keeps the trajectories it queries in a FIFO of its last ``max_size``
    (100) finished episodes, apart from the replay buffer; this mask selects the same steps in
    the buffer. While no episode has finished, the running ones count (so a first round with
    episodes longer than the warm-up still finds segments).

    Returns:
        Boolean mask of shape (size, n_envs), rows in chronological order.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    ids = buffer.episode_ids[buffer.chronological()]  # (size, n_envs)
    finished = ids < buffer._next_episode  # the running episode of column e has that id
    pool = ids[finished] if finished.any() else ids.reshape(-1)
    kept = np.unique(pool)[-episodes:]
    return np.isin(ids, kept)


def _valid_starts(buffer: TrueRewardReplayBuffer, segment_len: int,
                  recent_episodes: int | None = None) -> np.ndarray:
    """(slot positions in chronological order, env) of starts of segments inside one episode.

    Only the ``recent_episodes`` most recent finished episodes count, if given.
    """
    order = buffer.chronological()
    if len(order) < segment_len:
        return np.zeros((0, 2), dtype=np.int64)
    ids = buffer.episode_ids[order]  # (size, n_envs)
    # ids increase along chronological order in each env column, so a window whose first
    # and last ids agree lies inside one episode.
    same = ids[: len(order) - segment_len + 1] == ids[segment_len - 1 :]
    if recent_episodes is not None:
        same &= recent_episode_mask(buffer, recent_episodes)[: len(order) - segment_len + 1]
    return np.argwhere(same).astype(np.int64)


def sample_segment_pairs(
    buffer: TrueRewardReplayBuffer,
    n_pairs: int,
    segment_len: int,
    rng: np.random.Generator,
    recent_episodes: int | None = None,
) -> SegmentPairs | None:
    """Cut ``n_pairs`` random pairs of segments, each within one episode, from a buffer.

    Starts are uniform over all positions whose next ``segment_len`` steps belong to one
    episode; the two segments of a pair are drawn independently. (B-Pref draws an episode
    uniformly, then a start within it: the same for episodes of one length.)

    Args:
        buffer: the learner's buffer.
        n_pairs: how many pairs N.
        segment_len: steps T per segment.
        rng: random generator.
        recent_episodes: draw only from the this many most recent finished episodes
            (:func:`recent_episode_mask`; B-Pref's pool); None draws from the whole buffer.

    Returns:
        The pairs, or None when the buffer holds no segment of that length yet.
    """
    if segment_len < 1 or n_pairs < 1:
        raise ValueError(
            f"segment_len and n_pairs must be >= 1, got {segment_len} and {n_pairs}"
        )
    starts = _valid_starts(buffer, segment_len, recent_episodes)
    if len(starts) == 0:
        return None
    order = buffer.chronological()
    pick = starts[rng.integers(len(starts), size=(2, n_pairs))]  # (2, N, 2)
    steps = pick[..., 0:1] + np.arange(segment_len)  # (2, N, T) chronological positions
    slots = order[steps]
    envs = np.broadcast_to(pick[..., 1:2], slots.shape)
    obs = buffer.observations[slots, envs]
    obs = obs.reshape(*obs.shape[:3], -1)
    act = buffer.actions[slots, envs].reshape(*slots.shape, -1)
    seg = np.concatenate([obs, act], axis=-1).astype(np.float32)
    true = buffer.true_rewards[slots, envs]
    return SegmentPairs(seg[0], seg[1], true[0], true[1], slots=slots, envs=np.array(envs))


@dataclass
class PreferenceDataset:
    """Labelled segment pairs, grown one answer at a time (skipped answers are not added)."""

    seg0: np.ndarray | None = None
    """First segments, shape (N, T, D); None while empty."""
    seg1: np.ndarray | None = None
    """Second segments, shape (N, T, D)."""
    mu: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.float32))
    """Labels, shape (N,): 0.0, 0.5 or 1.0."""

    def __len__(self) -> int:
        return int(self.mu.shape[0])

    def add(self, seg0: np.ndarray, seg1: np.ndarray, mu: np.ndarray) -> None:
        """Append pairs: ``seg0``/``seg1`` of shape (n, T, D), ``mu`` of shape (n,)."""
        seg0 = np.asarray(seg0, dtype=np.float32)
        seg1 = np.asarray(seg1, dtype=np.float32)
        mu = np.asarray(mu, dtype=np.float32).reshape(-1)
        if seg0.shape != seg1.shape or seg0.ndim != 3 or mu.shape[0] != seg0.shape[0]:
            raise ValueError(
                f"seg0, seg1 and mu must have shapes (n, T, D), (n, T, D), (n,), got "
                f"{seg0.shape}, {seg1.shape}, {mu.shape}"
            )
        if self.seg0 is None:
            self.seg0, self.seg1 = seg0.copy(), seg1.copy()
        else:
            if seg0.shape[1:] != self.seg0.shape[1:]:
                raise ValueError(
                    f"segments must have shape (n, {', '.join(map(str, self.seg0.shape[1:]))}) "
                    f"like the stored ones, got {seg0.shape}"
                )
            self.seg0 = np.concatenate([self.seg0, seg0])
            self.seg1 = np.concatenate([self.seg1, seg1])
        self.mu = np.concatenate([self.mu, mu])

    def features(self) -> np.ndarray:
        """Labelled pairs flattened as in :meth:`SegmentPairs.features`, shape (N, 2 T D)."""
        if self.seg0 is None or self.seg1 is None:
            return np.zeros((0, 0), dtype=np.float32)
        n = len(self)
        return np.concatenate([self.seg0.reshape(n, -1), self.seg1.reshape(n, -1)], axis=1)
