"""EPIC, the Equivalent-Policy Invariant Comparison of reward functions (Gleave et al. 2021).

"Quantifying Differences in Reward Functions" (ICLR 2021) defines, for rewards R(s, a, s'), a
coverage distribution D over transitions and distributions D_S over states and D_A over
actions:

- the **canonically shaped** reward (their Eq. 1), with S, S' ~ D_S and A ~ D_A independent,

      C(R)(s, a, s') = R(s, a, s') + E[gamma R(s', A, S') - R(s, A, S') - gamma R(S, A, S')],

  which removes potential shaping: C(R + gamma Phi(s') - Phi(s)) = C(R);
- the **Pearson distance** D_rho(X, Y) = sqrt((1 - rho(X, Y)) / 2), in [0, 1], which ignores
  positive scale and shift;
- **EPIC**: D_EPIC(R_A, R_B) = D_rho(C(R_A)(S, A, S'), C(R_B)(S, A, S')), (S, A, S') ~ D.

So a reward and any potential-shaped, positively scaled copy of it are at distance 0, and a
reward and its negation at 1. Here the expectations are sample means (the paper's "sample-based
canonicalization"): ``states`` and ``actions`` are draws from D_S and D_A; the j-th mean sample
is (A_j, S'_j) = (actions[j], states[j]) and S_j = states[perm[j]] for a fixed permutation, so
that S and S' have the same sample mean and shaping cancels exactly (not only in expectation).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["RewardFn", "canonicalize", "epic_distance", "pearson_distance"]

RewardFn = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
"""``reward(obs (N, O), actions (N, A), next_obs (N, O)) -> rewards (N,)``."""


def pearson_distance(x: np.ndarray, y: np.ndarray) -> float:
    """sqrt((1 - rho) / 2) of two samples of equal length (rho: Pearson's correlation).

    Raises:
        ValueError: for samples of different shapes, fewer than 2 values, or a constant sample
            (rho is undefined).
    """
    a = np.asarray(x, dtype=np.float64).ravel()
    b = np.asarray(y, dtype=np.float64).ravel()
    if a.shape != b.shape or a.size < 2:
        raise ValueError(f"need two samples of the same length >= 2, got {a.shape}, {b.shape}")
    a, b = a - a.mean(), b - b.mean()
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na == 0 or nb == 0:
        raise ValueError("a constant reward has no Pearson correlation (EPIC is undefined)")
    rho = float(np.clip(a @ b / (na * nb), -1.0, 1.0))
    return float(np.sqrt((1.0 - rho) / 2.0))


def canonicalize(reward: RewardFn, obs: np.ndarray, actions: np.ndarray, next_obs: np.ndarray,
                 states: np.ndarray, mean_actions: np.ndarray, gamma: float,
                 rng: np.random.Generator | int = 0) -> np.ndarray:
    """C(R) at the transitions (obs, actions, next_obs), expectations as sample means.

    Args:
        reward: the reward function (:data:`RewardFn`).
        obs: states s, shape (N, O).
        actions: actions a, shape (N, A).
        next_obs: next states s', shape (N, O).
        states: M draws of D_S, shape (M, O).
        mean_actions: M draws of D_A, shape (M, A).
        gamma: the discount in [0, 1].
        rng: seeds the permutation that pairs S with S' (a generator or a seed).

    Returns:
        C(R)(s, a, s'), shape (N,).
    """
    obs, actions, next_obs = (np.asarray(v, dtype=np.float64) for v in (obs, actions, next_obs))
    states = np.asarray(states, dtype=np.float64)
    mean_actions = np.asarray(mean_actions, dtype=np.float64)
    n, m = len(obs), len(states)
    if not (len(actions) == len(next_obs) == n and n >= 1):
        raise ValueError(f"obs, actions and next_obs must have the same length >= 1, got "
                         f"{len(obs)}, {len(actions)}, {len(next_obs)}")
    if len(mean_actions) != m or m < 1:
        raise ValueError(f"states and mean_actions must have the same length >= 1, got "
                         f"{m} and {len(mean_actions)}")
    if not 0.0 <= gamma <= 1.0:
        raise ValueError(f"gamma must be in [0, 1], got {gamma}")
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    perm = gen.permutation(m)

    def mean_from(u: np.ndarray) -> np.ndarray:
        """E_{A, S'}[R(u, A, S')] for each row of u (N, O) -> (N,)."""
        rows = np.repeat(u, m, axis=0)
        r = reward(rows, np.tile(mean_actions, (len(u), 1)), np.tile(states, (len(u), 1)))
        return np.asarray(r, dtype=np.float64).reshape(len(u), m).mean(axis=1)

    direct = np.asarray(reward(obs, actions, next_obs), dtype=np.float64).reshape(n)
    constant = float(np.mean(reward(states[perm], mean_actions, states)))
    return direct + gamma * mean_from(next_obs) - mean_from(obs) - gamma * constant


def epic_distance(reward_a: RewardFn, reward_b: RewardFn, obs: np.ndarray, actions: np.ndarray,
                  next_obs: np.ndarray, states: np.ndarray, mean_actions: np.ndarray,
                  gamma: float, rng: np.random.Generator | int = 0) -> float:
    """D_EPIC(R_A, R_B): the Pearson distance of both canonicalized rewards over D.

    Args:
        reward_a: the first reward (:data:`RewardFn`).
        reward_b: the second reward.
        obs: states of N transitions drawn from the coverage distribution D, shape (N, O).
        actions: their actions, shape (N, A).
        next_obs: their next states, shape (N, O).
        states: M draws of D_S (the canonicalization's means), shape (M, O).
        mean_actions: M draws of D_A, shape (M, A).
        gamma: the discount.
        rng: seeds the pairing of the mean samples (the same for both rewards).

    Returns:
        The distance in [0, 1].
    """
    seed = rng.integers(2**32) if isinstance(rng, np.random.Generator) else rng
    ca = canonicalize(reward_a, obs, actions, next_obs, states, mean_actions, gamma, seed)
    cb = canonicalize(reward_b, obs, actions, next_obs, states, mean_actions, gamma, seed)
    return pearson_distance(ca, cb)
