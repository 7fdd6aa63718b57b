"""Vector-reward envs made as users make them print no "reward must be a float" warning.

pytest's ``filterwarnings`` hides that warning for the rest of the suite; here every warning is
recorded (``simplefilter("always")``), as a user's script outside pytest would see it.
"""

import warnings

import gymnasium as gym
import numpy as np
import pytest

import prefenvs  # noqa: F401  (registers the ids)
from prefenvs.envs.multi_objective import make_mosaic_env

FLOAT_WARNING = "must be a float"


def _warnings_of(make) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = make()
        env.reset(seed=0)
        env.action_space.seed(0)
        rewards = []
        for _ in range(3):
            _, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            rewards.append(reward)
            if terminated or truncated:
                env.reset()
        env.close()
    return [str(w.message) for w in caught], rewards


def test_social_nav_vector_reward_makes_no_float_warning():
    messages, rewards = _warnings_of(lambda: gym.make("prefenvs/SocialNav-v0"))
    assert np.shape(rewards[0]) == (5,)  # it is a vector reward ...
    assert not [m for m in messages if FLOAT_WARNING in m]  # ... and nothing says otherwise


def test_mosaic_env_of_an_mo_gymnasium_id_makes_no_float_warning():
    messages, rewards = _warnings_of(
        lambda: make_mosaic_env("mo-mountaincarcontinuous-v0", [0.5, 0.5]))
    assert np.ndim(rewards[0]) == 0
    assert not [m for m in messages if FLOAT_WARNING in m]


def test_the_checker_is_still_on_for_scalar_envs_and_when_asked():
    assert gym.spec("Pendulum-v1").disable_env_checker is False
    messages, _ = _warnings_of(
        lambda: gym.make("prefenvs/SocialNav-v0", disable_env_checker=False))
    assert [m for m in messages if FLOAT_WARNING in m]  # the warning this module keeps away


SCALAR_REWARD_IDS = ("prefenvs/CupAndBall-v0", "prefenvs/CartPoleAbsorbing-v0",
                     "prefenvs/CartPoleFixedHorizon-v0")


@pytest.mark.parametrize("env_id", [i for i in prefenvs.envs.ENV_IDS
                                    if i not in SCALAR_REWARD_IDS])
def test_every_vector_reward_id_is_registered_without_the_passive_checker(env_id):
    assert gym.spec(env_id).disable_env_checker is True
