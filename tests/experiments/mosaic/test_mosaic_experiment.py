"""The mosaic_ablation experiment: configs validate, a tiny run writes its folder."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from oracles.errors import ConfigError
from prefenvs.experiments.config import validate_config
from prefenvs.experiments.registry import load_experiment_config, run_experiment

CONFIGS = Path(__file__).parents[3] / "configs"


@pytest.mark.parametrize("name", ["mosaic_ablation.yaml", "mosaic_metaworld.yaml"])
def test_configs_validate(name):
    kind, config = load_experiment_config(CONFIGS / name)
    assert kind.name == "mosaic_ablation"
    assert config.conditions[:4] == ["preference", "mosaic_no_highlights", "mosaic",
                                     "weighted_mosaic"]
    assert len(config.tasks) >= 4


def test_bad_weights_name_the_key():
    from prefenvs.experiments.mosaic import MosaicAblationConfig

    bad = {"experiment": "mosaic_ablation",
           "tasks": [{"env_id": "prefenvs/SocialNav-v0", "weights": [1.0, 2.0]}]}
    with pytest.raises(ConfigError, match=r"tasks\.0\.weights must have 5 entries"):
        validate_config(bad, MosaicAblationConfig, "bad.yaml")


def test_tiny_run_writes_table_and_curves(tmp_path):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text("""
experiment: mosaic_ablation
tasks:
  - env_id: prefenvs/SocialNav-v0
    weights: [0.2, 0.3, 0.3, -0.1, 0.1]
conditions: [preference, weighted_mosaic]
seeds: [0, 1]
total_timesteps: 160
workers: 1
pebble: {max_feedback: 4, reward_batch: 2, num_interact: 40, segment_len: 8, unsup_steps: 32,
         reward_hidden: [16], reward_max_epochs: 3, large_batch: 2}
sac: {learning_starts: 32, batch_size: 16, net_arch: [16], buffer_size: 1000}
eval_freq: 80
eval_episodes: 1
""")
    out = run_experiment(cfg, tmp_path / "run", verbose=0)
    for name in ("config.yaml", "labels.sqlite", "metrics.csv", "table.md",
                 "learning_curves.png", "summary.md"):
        assert (out / name).is_file(), name
    with (out / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    # 2 conditions x 2 seeds x 2 evaluations x (total + weighted_total + 5 objectives)
    assert len(rows) == 2 * 2 * 2 * 7
    table = (out / "table.md").read_text()
    # two seeds: each cell is the mean without a CI, and says why
    assert table.count("(n = 2 < 3: no CI)") == 2 * 7 and " ± " not in table
    assert "weighted_mosaic" in table
    finals = [r for r in rows if r["objective"] == "total" and r["timestep"] == "160"]
    assert len(finals) == 4
    for final in finals:  # Total is the paper's plain sum of the objectives' returns
        parts = [float(r["value"]) for r in rows if r["seed"] == final["seed"]
                 and r["condition"] == final["condition"] and r["timestep"] == "160"
                 and r["objective"] not in ("total", "weighted_total")]
        assert float(final["value"]) == pytest.approx(sum(parts))
    summary = (out / "summary.md").read_text()
    assert summary.count("You care most about") == 2  # Step D for both weighted_mosaic seeds



def test_oracle_weights_condition_trains_on_the_true_weights_throughout():
    """``mosaic_oracle_weights`` is MOSAIC w/o highlights whose Ω_w stays |w| / Σ|w| through
    every feedback round (the text is still parsed, but never sets the weights)."""
    import numpy as np

    import prefenvs  # noqa: F401
    from agents.common.text import features_for_env
    from agents.mosaic import MOSAIC
    from oracles import MultiObjectiveTeacher
    from prefenvs.envs.multi_objective import make_mosaic_env
    from prefenvs.experiments.mosaic.runner import condition_settings

    w = [0.4, 0.6, 0.6, -0.2, 0.2]  # sum |w| = 2: the oracle's weights are normalized
    oracle = [0.2, 0.3, 0.3, 0.1, 0.1]
    features = features_for_env("prefenvs/SocialNav-v0")

    def learned(condition: str) -> MOSAIC:
        model = MOSAIC("MlpPolicy", make_mosaic_env("prefenvs/SocialNav-v0", np.array(w)),
                       MultiObjectiveTeacher(w, features, seed=0), features=features, seed=0,
                       learning_starts=32, unsup_steps=32, num_interact=40, reward_batch=2,
                       max_feedback=4, segment_len=8, large_batch=2, reward_hidden=(8,),
                       reward_max_epochs=2, batch_size=16, policy_kwargs={"net_arch": [16]},
                       **condition_settings(condition, w))
        return model.learn(160)

    assert condition_settings("mosaic_oracle_weights", w) == {
        **condition_settings("mosaic_no_highlights", w), "weights": oracle}
    model = learned("mosaic_oracle_weights")
    assert model.rounds == 2 and len(model.parsed_texts) == 4
    np.testing.assert_allclose(model.reward_model.weights, oracle)
    # the same learner with the text's Ω_w ends elsewhere
    assert not np.allclose(learned("mosaic_no_highlights").reward_model.weights, oracle)
