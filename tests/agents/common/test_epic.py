"""EPIC (agents.common.epic) on rewards whose distance is known, and against a dense solve."""

from __future__ import annotations

import numpy as np
import pytest

from agents.common.epic import canonicalize, epic_distance, pearson_distance

GAMMA = 0.9


def _samples(seed: int = 0, n: int = 300, m: int = 200):
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(n, 3))
    act = rng.uniform(-1, 1, size=(n, 2))
    nxt = obs + 0.1 * rng.normal(size=(n, 3))
    return obs, act, nxt, rng.normal(size=(m, 3)), rng.uniform(-1, 1, size=(m, 2))


def reward(s, a, s2):
    return np.sin(s[:, 0]) * a[:, 0] - s2[:, 1] ** 2 + 0.3 * a[:, 1] * s[:, 2]


def phi(s):
    return np.cos(s[:, 0]) + s[:, 1] * s[:, 2]


def test_potential_shaping_scaling_and_negation_give_the_known_distances():
    data = _samples()
    shaped = lambda s, a, s2: 3.0 * (reward(s, a, s2) + GAMMA * phi(s2) - phi(s)) + 7.0  # noqa: E731
    assert epic_distance(reward, reward, *data, GAMMA) == pytest.approx(0.0, abs=1e-6)
    assert epic_distance(reward, shaped, *data, GAMMA) == pytest.approx(0.0, abs=1e-6)
    assert epic_distance(reward, lambda s, a, s2: -reward(s, a, s2), *data, GAMMA) == (
        pytest.approx(1.0, abs=1e-6))
    other = lambda s, a, s2: s[:, 1] * a[:, 1] + np.abs(s2[:, 0])  # noqa: E731
    d = epic_distance(reward, other, *data, GAMMA)
    assert 0.1 < d < 0.9
    # a potential-shaped copy is not at distance 0 without the canonicalization
    raw = pearson_distance(reward(*data[:3]), shaped(*data[:3]))
    assert raw > 0.05


def test_sample_canonicalization_matches_the_dense_expectation_of_a_tabular_reward():
    rng = np.random.default_rng(3)
    n_s, n_a = 5, 3
    table = rng.normal(size=(n_s, n_a, n_s))

    def tab(s, a, s2):
        return table[s[:, 0].astype(int), a[:, 0].astype(int), s2[:, 0].astype(int)]

    # D_S, D_A uniform: mean samples cover S' x A exactly once each
    states = np.repeat(np.arange(n_s), n_a)[:, None].astype(float)
    acts = np.tile(np.arange(n_a), n_s)[:, None].astype(float)
    s, a, s2 = (x.ravel()[:, None].astype(float) for x in np.meshgrid(
        np.arange(n_s), np.arange(n_a), np.arange(n_s), indexing="ij"))
    got = canonicalize(tab, s, a, s2, states, acts, GAMMA)
    # dense: C = R + gamma E[R(s', A, S')] - E[R(s, A, S')] - gamma E[R(S, A, S')]
    mean_from = table.mean(axis=(1, 2))
    dense = (table + GAMMA * mean_from[None, None, :] - mean_from[:, None, None]
             - GAMMA * table.mean())
    diff = got - dense.ravel()
    # the constant term is a sample mean over S paired with S' (not the full product): C is
    # exact up to that constant, which no Pearson distance sees
    assert np.ptp(diff) < 1e-9


def test_bad_input_is_named():
    data = _samples()
    with pytest.raises(ValueError, match="constant"):
        epic_distance(reward, lambda s, a, s2: np.zeros(len(s)), *data, GAMMA)
    with pytest.raises(ValueError, match="gamma"):
        canonicalize(reward, *data, gamma=1.5)
    with pytest.raises(ValueError, match="same length"):
        pearson_distance(np.zeros(3), np.zeros(4))
