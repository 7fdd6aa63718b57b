import numpy as np
from gymnasium import spaces

from agents.common.buffers import PreferenceDataset, TrueRewardReplayBuffer, sample_segment_pairs


def _filled(rng, size=80, n=60, n_envs=2):  # size / n_envs slots
    obs_space = spaces.Box(-10, 10, (1,), np.float32)
    act_space = spaces.Box(-1, 1, (1,), np.float32)
    buf = TrueRewardReplayBuffer(size, obs_space, act_space, device="cpu", n_envs=n_envs)
    lengths = [[7, 13, 9], [11, 5]]
    t = np.zeros(n_envs, dtype=int)
    episode = np.zeros(n_envs, dtype=int)
    for step in range(n):
        done = np.zeros(n_envs)
        for e in range(n_envs):
            t[e] += 1
            if t[e] >= lengths[e][episode[e] % len(lengths[e])]:
                done[e], t[e] = 1.0, 0
                episode[e] += 1
        o = np.full((n_envs, 1), step, np.float32)
        buf.add(o, o + 1, rng.uniform(-1, 1, (n_envs, 1)), o[:, 0] * 10 + np.arange(n_envs),
                done, [{}] * n_envs)
    return buf


def test_segments_stay_inside_episodes_and_carry_true_rewards(rng):
    buf = _filled(rng)  # wrapped around: 60 steps in 40 slots
    assert buf.full
    pairs = sample_segment_pairs(buf, 200, 4, rng)
    assert pairs.seg0.shape == (200, 4, 2) and pairs.true0.shape == (200, 4)
    for seg, true in ((pairs.seg0, pairs.true0), (pairs.seg1, pairs.true1)):
        steps = seg[:, :, 0]
        np.testing.assert_array_equal(np.diff(steps, axis=1), 1.0)  # consecutive in time
        env = np.round(true[:, 0] - steps[:, 0] * 10).astype(int)
        np.testing.assert_allclose(true, steps * 10 + env[:, None])  # true rewards aligned
        for s, e in zip(steps[:, 0].astype(int), env, strict=True):
            slots = (np.arange(4) + s) % 40
            assert len(set(buf.episode_ids[slots, e])) == 1
            assert s >= 20  # only the 40 newest steps are still stored
    assert np.all(buf.rewards == 0)  # no reward hook: the agent sees no true reward
    assert sample_segment_pairs(buf, 1, 41, rng) is None


def test_episode_stats_and_dataset(rng):
    buf = _filled(rng, size=100, n=25, n_envs=1)  # episodes of 7, 13 steps, then 9 running
    assert list(buf.episode_lengths) == [7, 13]
    assert buf.episode_returns[0] == sum(10 * s for s in range(7))
    ds = PreferenceDataset()
    ds.add(np.zeros((2, 3, 4)), np.ones((2, 3, 4)), [0.0, 1.0])
    ds.add(np.zeros((1, 3, 4)), np.ones((1, 3, 4)), [0.5])
    assert len(ds) == 3 and ds.features().shape == (3, 24)
    np.testing.assert_array_equal(ds.mu, [0.0, 1.0, 0.5])
