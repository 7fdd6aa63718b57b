"""Any Box-action gymnasium id runs in a PEBBLE config, any vector-reward env in a MOSAIC
config; other envs get an error naming the problem before a run folder is made."""

import csv

import pytest

from oracles.errors import ConfigError
from prefenvs.experiments.config import validate_config
from prefenvs.experiments.mosaic import MosaicAblationConfig, run_mosaic_ablation
from prefenvs.experiments.pebble import PebbleConfig, _make_env, check_pebble_env, run_pebble

TINY_PEBBLE = {
    "total_timesteps": 120, "eval_freq": 60, "eval_episodes": 1, "seeds": [0], "workers": 1,
    "pebble": {"max_feedback": 4, "reward_batch": 2, "num_interact": 40, "unsup_steps": 30,
               "segment_len": 8, "large_batch": 2, "reward_hidden": [8], "reward_max_epochs": 2},
    "sac": {"learning_starts": 30, "batch_size": 16, "net_arch": [8], "device": "cpu",
            "buffer_size": 1000}}


def test_pebble_runs_a_multi_objective_box_env_on_the_weighted_reward(tmp_path):
    config = PebbleConfig.model_validate({**TINY_PEBBLE, "env_id": "mo-mountaincarcontinuous-v0",
                                          "env_kwargs": {"max_episode_steps": 50}})
    env = _make_env(config.model_copy(update={"reward_weights": [2.0, -1.0]}), 0)
    _, reward, *_, info = env.step(env.action_space.sample())
    assert reward == pytest.approx(2 * info["vector_reward"][0] - info["vector_reward"][1])
    out = run_pebble(config, tmp_path / "run", verbose=0)
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [int(r["timestep"]) for r in rows] == [60, 120]
    assert all(float(r["eval_return"]) < 0 for r in rows)  # sum of time and fuel penalties


def test_pebble_refuses_discrete_actions_and_stray_weights_before_a_run(tmp_path):
    with pytest.raises(ConfigError, match=r"'CartPole-v1' has action space Discrete\(2\).*Box"
                                          r".*use learner: prefppo"):
        run_pebble(PebbleConfig(env_id="CartPole-v1"), tmp_path / "a", verbose=0)
    check_pebble_env(PebbleConfig(env_id="CartPole-v1", learner="prefppo"))  # PPO takes it
    with pytest.raises(ConfigError, match="'Pendulum-v1' has a scalar reward"):
        run_pebble(PebbleConfig(env_id="Pendulum-v1", reward_weights=[1.0]), tmp_path / "b",
                   verbose=0)
    with pytest.raises(ConfigError, match=r"reward's shape \(2,\).*got 3"):
        run_pebble(PebbleConfig(env_id="mo-mountaincarcontinuous-v0",
                                reward_weights=[1, 1, 1]), tmp_path / "c", verbose=0)
    assert not any(tmp_path.iterdir())  # refused before any run folder


def test_mosaic_runs_a_vector_reward_env_without_built_in_names(tmp_path):
    config = validate_config({
        "experiment": "mosaic_ablation",
        "tasks": [{"env_id": "mo-mountaincarcontinuous-v0", "weights": [1.0, -0.5],
                   "env_kwargs": {"max_episode_steps": 40}}],
        "conditions": ["mosaic"], "seeds": [0], "total_timesteps": 80, "workers": 1,
        "pebble": {"max_feedback": 4, "reward_batch": 2, "num_interact": 40, "segment_len": 8,
                   "unsup_steps": 16, "reward_hidden": [8], "reward_max_epochs": 2,
                   "large_batch": 2},
        "sac": {"learning_starts": 16, "batch_size": 8, "net_arch": [8], "buffer_size": 500},
        "eval_freq": 40, "eval_episodes": 1}, MosaicAblationConfig, "test")
    assert config.tasks[0].objective_names(2) == ("objective 1", "objective 2")
    out = run_mosaic_ablation(config, tmp_path / "run", verbose=0)
    objectives = {r["objective"] for r in csv.DictReader((out / "metrics.csv").open())}
    assert {"objective 1", "objective 2", "total"} <= objectives
    named = config.tasks[0].model_copy(update={"objectives": ["time", "fuel"]})
    assert named.objective_names(2) == ("time", "fuel")


def test_mosaic_refuses_scalar_rewards_and_wrong_counts(tmp_path):
    def config(env_id, weights, **task):
        return MosaicAblationConfig.model_validate({
            "tasks": [{"env_id": env_id, "weights": weights, **task}]})

    with pytest.raises(ConfigError, match="'Pendulum-v1' has a scalar reward; MOSAIC needs a "
                                          "vector reward"):
        run_mosaic_ablation(config("Pendulum-v1", [1.0]), tmp_path / "a", verbose=0)
    with pytest.raises(ConfigError, match="has 2 objectives; weights has 3"):
        run_mosaic_ablation(config("mo-mountaincarcontinuous-v0", [1, 1, 1]), tmp_path / "b",
                            verbose=0)
    with pytest.raises(ValueError, match=r"weights must have 1 entries \(objectives \['fuel'\]"):
        config("mo-mountaincarcontinuous-v0", [1, 1], objectives=["fuel"])
    with pytest.raises(ValueError, match="not a registered gymnasium id"):
        config("mo-nothing-v0", [1, 1])
    assert not any(tmp_path.iterdir())
