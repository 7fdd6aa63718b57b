"""The fixed-horizon CartPole: CartPole-v1's steps and rewards until it would end, then an
absorbing state rewarded 0 until step 500."""

import gymnasium as gym
import numpy as np

import prefenvs  # noqa: F401  (registers the ids)


def test_it_follows_cartpole_v1_then_keeps_going_without_reward():
    fixed, plain = gym.make("prefenvs/CartPoleFixedHorizon-v0"), gym.make("CartPole-v1")
    obs_f, _ = fixed.reset(seed=3)
    obs_p, _ = plain.reset(seed=3)
    total_f = total_p = 0.0
    done_p, steps = False, 0
    while True:
        obs_f, r_f, term, trunc, _ = fixed.step(1)  # always push right: falls within ~10 steps
        steps += 1
        total_f += r_f
        assert not term
        if not done_p:
            obs_p, r_p, t_p, _, _ = plain.step(1)
            np.testing.assert_array_equal(obs_f, obs_p)
            assert r_f == r_p == 1.0
            total_p += r_p
            done_p = t_p
        else:  # absorbing: CartPole-v1's last observation, no reward
            np.testing.assert_array_equal(obs_f, obs_p)
            assert r_f == 0.0
        if trunc:
            break
    assert steps == 500 and 0 < total_p < 50
    assert total_f == total_p  # CartPole-v1's return

