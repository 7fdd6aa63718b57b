"""The fixed-horizon CartPole: CartPole-v1's steps and rewards until it would end, then an
absorbing state rewarded 0 until step 500."""

import gymnasium as gym
import numpy as np
import pytest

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



def _balance(obs: np.ndarray) -> int:
    """A PD controller that keeps CartPole up for 500 steps from CartPole's starts."""
    x, x_dot, theta, theta_dot = obs
    return int(theta + 0.5 * theta_dot + 0.01 * x + 0.1 * x_dot > 0)


def test_absorbing_steps_truncate_the_episode_k_steps_after_the_fall():
    env = gym.make("prefenvs/CartPoleAbsorbing-v0")
    plain = gym.make("CartPole-v1")
    assert env.unwrapped is not None and env.get_wrapper_attr("absorbing_steps") == 25
    obs, _ = env.reset(seed=5)
    plain.reset(seed=5)
    total = plain_total = 0.0
    steps = fell_at = 0
    while True:
        obs, r, term, trunc, _ = env.step(0)
        steps += 1
        total += r
        assert not term  # never a termination signal
        if not fell_at:
            _, r_p, t_p, _, _ = plain.step(0)
            plain_total += r_p
            fell_at = steps if t_p else 0
        if trunc:
            break
    assert 0 < fell_at < 30
    assert steps == fell_at + 25  # the step that left the bounds, then 25 absorbing steps
    assert total == plain_total  # CartPole-v1's return


def test_absorbing_steps_leave_a_balancing_policy_its_500_steps():
    env = gym.make("prefenvs/CartPoleAbsorbing-v0")
    obs, _ = env.reset(seed=0)
    total, steps, trunc = 0.0, 0, False
    while not trunc:
        obs, r, term, trunc, _ = env.step(_balance(obs))
        total, steps = total + r, steps + 1
    assert steps == 500 and total == 500.0


def test_sb3_sees_a_truncation_with_the_absorbing_observation_to_bootstrap():
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env("prefenvs/CartPoleAbsorbing-v0", n_envs=1, seed=1)
    venv.reset()
    for _ in range(100):
        _, _, dones, infos = venv.step(np.array([1]))
        if dones[0]:
            break
    assert dones[0] and infos[0]["TimeLimit.truncated"]
    x, _, theta, _ = infos[0]["terminal_observation"]
    assert abs(x) > 2.4 or abs(theta) > 12 * 2 * np.pi / 360  # the absorbing state, outside


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "25", "abc"])
def test_a_bad_absorbing_steps_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="absorbing_steps"):
        gym.make("prefenvs/CartPoleFixedHorizon-v0", absorbing_steps=bad)
