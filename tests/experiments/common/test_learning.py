"""The shared learning recipe's parts: the seeded-episode evaluation against a closed form, the
checkpoint interval it insists on, and what a learning run's checkpoints pickle."""

import re
import zipfile

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium import spaces

from prefenvs.experiments.common.learning import mean_return, run_learner
from prefenvs.experiments.registry import run_experiment


class _Steps(gym.Env):
    """Episodes of ``3 + seed % 2`` steps; step t (from 1) pays t, its info the vector (t, -1)."""

    observation_space = spaces.Box(-1, 1, (1,), np.float32)
    action_space = spaces.Box(-1, 1, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t, self.length = 0, 3 + (seed or 0) % 2
        return np.zeros(1, np.float32), {}

    def step(self, action):
        self.t += 1
        info = {"vector_reward": np.array([self.t, -1.0])}
        return np.zeros(1, np.float32), float(self.t), False, self.t == self.length, info


def test_mean_return_is_the_mean_of_the_seeded_episodes_sums():
    env = _Steps()
    # seeds 4, 5, 6: lengths 3, 4, 3, returns 6, 10, 6
    assert mean_return(lambda o: np.zeros(1), env, 3, 4) == pytest.approx(22 / 3)
    vector = mean_return(lambda o: np.zeros(1), env, 3, 4,
                         lambda _, info: np.asarray(info["vector_reward"], dtype=float))
    np.testing.assert_allclose(vector, [22 / 3, -10 / 3])


@pytest.mark.parametrize("every", [{}, {"every_rounds": 1, "every_steps": 10}])
def test_run_learner_takes_exactly_one_checkpoint_interval(tmp_path, every):
    with pytest.raises(ValueError, match=re.escape("give one of every_rounds and every_steps")):
        run_learner(None, None, None, None, lambda: None, total_timesteps=1, logs=tmp_path,
                    verbose=0, **every)


def test_a_learning_runs_checkpoints_pickle_no_experiments_class(tmp_path):
    """Moving an experiments module changes no path recorded in a checkpoint: none is in one."""
    config = {
        "experiment": "pebble", "env_id": "Pendulum-v1", "total_timesteps": 200, "seeds": [0],
        "sac_baseline": True, "teacher": {"preset": "mistake"},
        "pebble": {"max_feedback": 8, "reward_batch": 4, "num_interact": 50, "segment_len": 10,
                   "unsup_steps": 50, "large_batch": 2, "reward_hidden": [8],
                   "reward_max_epochs": 2},
        "sac": {"learning_starts": 50, "batch_size": 16, "net_arch": [8], "buffer_size": 1000,
                "device": "cpu"},
        "eval_freq": 100, "eval_episodes": 1, "workers": 1,
    }
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(config))
    out = run_experiment(path, tmp_path / "run", verbose=0)
    pickles = sorted((out / "checkpoints").rglob("*.pkl")) + sorted(out.rglob("*.zip"))
    assert {p.name for p in pickles} >= {"runtime.pkl", "buffer.pkl", "model.zip"}
    for p in pickles:
        blobs = ([zipfile.ZipFile(p).read(n) for n in zipfile.ZipFile(p).namelist()]
                 if p.suffix == ".zip" else [p.read_bytes()])
        assert not any(b"prefenvs.experiments" in b for b in blobs), p
