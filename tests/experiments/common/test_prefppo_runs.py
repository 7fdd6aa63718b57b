"""``learner: prefppo`` in the pebble and feedback_kinds experiment kinds: baseline, resume."""

import collections
import csv

import pytest
import yaml

from oracles import LabelStore
from oracles.simulated.scripted import ScriptedTeacher
from prefenvs.experiments.feedback_kinds import FeedbackKindsConfig, run_feedback_kinds
from prefenvs.experiments.registry import run_experiment

PPO = {"n_envs": 2, "n_steps": 32, "batch_size": 32, "n_epochs": 1, "net_arch": [16]}
CONFIG = {
    "experiment": "pebble", "learner": "prefppo",
    "env_id": "prefenvs/CartPoleFixedHorizon-v0", "eval_env_id": "CartPole-v1",
    "total_timesteps": 320, "seeds": [0], "sac_baseline": True,
    "teacher": {"preset": "oracle"},
    "pebble": {"max_feedback": 12, "reward_batch": 4, "num_interact": 64, "segment_len": 5,
               "unsup_steps": 0, "large_batch": 2, "reward_hidden": [16],
               "reward_max_epochs": 3},
    "ppo": PPO, "eval_freq": 160, "eval_episodes": 1, "workers": 1,
}


class Crash(Exception):
    """The process dies (in the test: an exception out of the run)."""


def test_a_prefppo_run_beside_ppo_resumes_without_asking_twice(tmp_path, monkeypatch):
    path, out = tmp_path / "prefppo.yaml", tmp_path / "run"
    path.write_text(yaml.safe_dump(CONFIG))
    compare = ScriptedTeacher.compare
    calls = {"n": 0}

    def dies_in_round_two(self, query):
        calls["n"] += 1
        if calls["n"] == 7:  # round 1 (4 answers) is checkpointed; 2 answers of round 2
            raise Crash
        return compare(self, query)

    monkeypatch.setattr(ScriptedTeacher, "compare", dies_in_round_two)
    with pytest.raises(Crash):
        run_experiment(path, out, verbose=0)
    with LabelStore(out / "labels.sqlite", create=False) as store:
        assert store.count() == 6 and len(store.pending()) == 1
    calls["n"] = -10**6
    run_experiment(path, out, verbose=0)
    with LabelStore(out / "labels.sqlite", create=False) as store:
        answers = store.answers()
    assert len(answers) == 12
    assert max(collections.Counter(a.query_id for a in answers).values()) == 1
    with open(out / "metrics.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {(r["learner"], r["timestep"]) for r in rows} == {
        ("prefppo", "160"), ("prefppo", "320"), ("ppo", "160"), ("ppo", "320")}
    summary = (out / "summary.md").read_text()
    assert summary.startswith("# PrefPPO on prefenvs/CartPoleFixedHorizon-v0")
    assert "PPO (true reward)" in summary
    assert (out / "ppo_seed0.zip").is_file() and (out / "model_seed0.zip").is_file()


def test_feedback_kinds_with_prefppo_on_cartpole(tmp_path):
    config = FeedbackKindsConfig.model_validate({
        "tasks": [{"env_id": "prefenvs/CartPoleFixedHorizon-v0", "rating_range": [0.0, 1.0]}],
        "learner": "prefppo", "kinds": ["choice"], "budgets": [4], "rounds": 2,
        "seeds": [0], "total_timesteps": 192, "feedback_k": 3, "workers": 1,
        "eval_episodes": 1, "ppo": PPO,
        "pebble": {"num_interact": 64, "segment_len": 5, "large_batch": 2, "unsup_steps": 0,
                   "reward_hidden": [8], "reward_max_epochs": 3},
    })
    out = run_feedback_kinds(config, tmp_path / "run", verbose=0)
    with (out / "metrics.csv").open() as fh:
        rows = {r["kind"]: r for r in csv.DictReader(fh)}
    assert int(rows["choice"]["queries"]) == 4
    # normalized by PPO on the true reward and a uniformly random discrete policy
    assert float(rows["choice"]["sac_return"]) > 0 and float(rows["choice"]["random_return"]) > 0
    with pytest.raises(ValueError, match="kind 'text' is MOSAIC's"):
        FeedbackKindsConfig.model_validate({**config.model_dump(), "kinds": ["text"]})
