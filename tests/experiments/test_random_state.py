"""A checkpoint's env snapshot comes back mid-episode, physics included, and its random states
come back after SB3's load reseeded them."""

import pickle
import random

import gymnasium as gym
import numpy as np
import pytest

import prefenvs  # noqa: F401  (registers prefenvs/ ids)
from prefenvs.experiments.random_state import capture, dump_env, restore


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "Hopper-v5", "prefenvs/CupAndBall-v0"])
def test_a_pickled_env_goes_on_with_its_episode(env_id):
    if env_id.startswith("Hopper"):
        pytest.importorskip("mujoco")
    env = gym.make(env_id)
    env.reset(seed=3)
    for _ in range(5):
        env.step(env.action_space.sample())
    copy = pickle.loads(dump_env(env))
    for _ in range(20):  # the same steps, the same random resets of the next episode
        action = env.action_space.sample()
        assert np.array_equal(action, copy.action_space.sample())
        mine, theirs = env.step(action), copy.step(action)
        assert np.array_equal(mine[0], theirs[0]) and mine[1:4] == theirs[1:4]
    assert np.array_equal(env.reset()[0], copy.reset()[0])


def test_random_states_come_back_after_they_were_drawn_on(tmp_path):
    import torch as th
    from stable_baselines3 import SAC

    from oracles import ScriptedTeacher

    model = SAC("MlpPolicy", gym.make("Pendulum-v1"), seed=0)
    evaluation, teacher = gym.make("Pendulum-v1"), ScriptedTeacher("noisy", rng=1)
    evaluation.reset(seed=2)

    def draws():
        return (random.random(), np.random.rand(), float(th.rand(1)),
                model.action_space.sample().tolist(), evaluation.reset()[0].tolist(),
                teacher.rng.random())

    saved = capture(model, teacher, [evaluation])
    first = draws()
    model.set_random_seed(0)  # what SB3's load does
    restore(saved, model, teacher, [evaluation])
    assert draws() == first
    with pytest.raises(ValueError, match="generators of 1 envs"):
        restore(saved, model, teacher, [])
