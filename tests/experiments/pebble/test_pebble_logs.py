"""The PEBBLE runner: logs on a step interval, the true-reward SAC baseline, success rates."""

import csv
import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3.common.monitor import Monitor

from prefenvs.experiments.pebble import PebbleConfig, evaluate_with_success, run_pebble


def _tiny(**overrides) -> PebbleConfig:
    return PebbleConfig.model_validate({
        "env_id": "Pendulum-v1",
        "env_kwargs": {"max_episode_steps": 1000},  # no episode ends within the run
        "total_timesteps": 300, "eval_freq": 100, "eval_episodes": 1, "seeds": [0],
        "workers": 1,
        "pebble": {"max_feedback": 10, "reward_batch": 5, "num_interact": 100,
                   "unsup_steps": 50, "segment_len": 10, "large_batch": 2,
                   "reward_hidden": [8], "reward_max_epochs": 2},
        "sac": {"learning_starts": 50, "batch_size": 16, "net_arch": [8], "device": "cpu",
                "buffer_size": 1000},
        **overrides,
    })


def test_logs_are_written_every_eval_freq_steps_before_any_episode_ends(tmp_path):
    out = run_pebble(_tiny(), tmp_path, verbose=0)
    logs = out / "logs" / "seed0"
    rows = [r for r in csv.DictReader((logs / "progress.csv").open())
            if r["time/total_timesteps"]]  # the runner's final dump writes train/ keys only
    steps = [int(float(r["time/total_timesteps"])) for r in rows]
    assert steps[:3] == [100, 200, 300]  # a 1000-step episode never ended
    assert all(r["eval/mean_reward"] != "" for r in rows[:3])
    assert all("rollout/ep_rew_mean" not in r or r["rollout/ep_rew_mean"] == "" for r in rows)
    events = list(logs.glob("events.out.tfevents.*"))
    assert events and events[0].stat().st_size > 200  # more than the file header


def test_device_cpu_reaches_the_policy_and_the_reward_models(tmp_path):
    from agents import PEBBLE

    out = run_pebble(_tiny(total_timesteps=100), tmp_path, verbose=0)
    saved = (out / "config.yaml").read_text()
    assert "device: cpu" in saved
    model = PEBBLE.load(out / "model_seed0.zip", device="cpu", teacher=_Never())
    assert model.device == torch.device("cpu")
    assert {p.device.type for p in model.policy.parameters()} == {"cpu"}
    assert {p.device.type for p in model.reward_model.members.parameters()} == {"cpu"}


class _Never:
    def compare(self, query):
        raise AssertionError("not asked")


class _Reach(gym.Env):
    """Three-step episodes; ``info["success"]`` on the last step when the action is positive."""

    observation_space = gym.spaces.Box(-1, 1, (1,), np.float32)
    action_space = gym.spaces.Box(-1, 1, (1,), np.float32)

    def __init__(self, report: bool = True):
        self.report = report

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, np.float32), {}

    def step(self, action):
        self.t += 1
        done = self.t == 3
        info = {"success": float(done and action[0] > 0)} if self.report else {}
        return np.zeros(1, np.float32), 1.0, done, False, info


class _Constant:
    def __init__(self, value: float):
        self.value = value

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.full((len(obs), 1), self.value, np.float32), None


@pytest.mark.parametrize("value, rate", [(0.5, 1.0), (-0.5, 0.0)])
def test_success_rate_counts_episodes_with_any_success(value, rate):
    assert evaluate_with_success(_Constant(value), Monitor(_Reach()), 4) == (3.0, rate)


def test_no_success_key_gives_nan():
    mean, rate = evaluate_with_success(_Constant(0.5), Monitor(_Reach(report=False)), 2)
    assert mean == 3.0 and math.isnan(rate)


def test_sac_baseline_runs_beside_pebble_and_resumes(tmp_path):
    config = _tiny(total_timesteps=200, seeds=[0, 1], sac_baseline=True)
    out = run_pebble(config, tmp_path / "run", verbose=0)
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    by = {(r["learner"], r["seed"]): r for r in rows if r["timestep"] == "200"}
    assert set(by) == {("pebble", "0"), ("pebble", "1"), ("sac", "0"), ("sac", "1")}
    assert by[("sac", "0")]["labeled_feedback"] == "0" and by[("pebble", "0")]["feedback"] != "0"
    assert all(r["success_rate"] == "nan" for r in rows)  # Pendulum reports no success
    assert (out / "sac_seed1.zip").is_file() and (out / "learning_curve.png").is_file()
    summary = (out / "summary.md").read_text()
    assert "| sac | 0 |" in summary and "SAC (true reward)" in summary
    before = (out / "metrics.csv").read_text()
    again = run_pebble(config, out, verbose=0)  # finished runs are taken as they are
    assert (again / "metrics.csv").read_text() == before
