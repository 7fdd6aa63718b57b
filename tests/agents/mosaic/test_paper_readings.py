"""MOSAIC's paper readings: the literal variance, the paper's corridor, partial mentions, μ
inheritance."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import prefenvs  # noqa: F401
from agents.common.text import features_for_env
from agents.mosaic import MOSAIC, MultiObjectiveReward
from agents.mosaic.learner import QUERY_SAMPLING
from oracles import Comparison, ComparisonAnswer
from oracles.simulated.multi_objective import MultiObjectiveTeacher
from prefenvs.envs.multi_objective import make_mosaic_env
from prefenvs.envs.social_nav import OBJECTIVES, PAPER_OBJECTIVES


def test_literal_variance_brute_force():
    """Σ_i Ω_wi (R_i - μ̄)², R_i objective i's member-mean return, μ̄ the mean over the R_i."""
    rng = np.random.default_rng(0)
    model = MultiObjectiveReward(3, 3, [0.2, 0.3, 0.5], seed=1, n_members=4, hidden_sizes=(8,))
    seg0, seg1 = rng.normal(size=(2, 6, 5, 3)).astype(np.float32)
    expected = np.zeros(6)
    for seg in (seg0, seg1):
        with th.no_grad():  # objective i's return: mean over its members of the summed steps
            R = np.array([[np.mean([sum(float(m(th.as_tensor(seg[b, t]))) for t in range(5))
                                    for m in ens.members]) for b in range(6)]
                          for ens in model.ensembles])  # (k, B)
        expected += sum(w * (R[i] - R.mean(axis=0)) ** 2
                        for i, w in enumerate(model.weights))
    got = model.weighted_variance(seg0, seg1, literal=True)
    np.testing.assert_allclose(got, expected, rtol=1e-4)
    # not the default score: that one is zero for agreeing members, this one is not
    assert not np.allclose(got, model.weighted_variance(seg0, seg1))
    assert "literal_weighted_variance" in QUERY_SAMPLING


def test_paper_corridor_has_the_four_features_of_the_extended_one():
    assert features_for_env("prefenvs/SocialNavPaper-v0") == PAPER_OBJECTIVES
    assert PAPER_OBJECTIVES == ("goal", "humans", "speed", "walls")
    paper = gym.make("prefenvs/SocialNavPaper-v0")
    extended = gym.make("prefenvs/SocialNav-v0")
    assert paper.unwrapped.reward_space.shape == (4,)
    cols = [OBJECTIVES.index(o) for o in PAPER_OBJECTIVES]
    np.testing.assert_array_equal(paper.unwrapped.reward_space.high,
                                  extended.unwrapped.reward_space.high[cols])
    paper.reset(seed=3)
    extended.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(30):
        a = rng.uniform(-1, 1, 2).astype(np.float32)
        _, rp, *_ = paper.step(a)
        _, re, *_ = extended.step(a)
        np.testing.assert_allclose(rp, re[cols])
    with pytest.raises(ValueError, match="objective_set"):
        gym.make("prefenvs/SocialNav-v0", objective_set="five")


def _query(r):
    zeros = np.zeros((r.shape[1], 3))
    return Comparison(zeros, zeros + 1, features=PAPER_OBJECTIVES,
                      context={"vector_rewards": r.tolist()})


def test_teacher_mentions_only_the_objectives_its_reasons_name():
    w = np.array([0.4, 0.3, -0.2, 0.1])
    r = np.zeros((2, 10, 4))
    r[1, :, 0] = 1.0   # B much closer to the goal: the biggest reason
    r[1, :, 1] = 0.5   # and further from people: the second
    r[1, :, 3] = 0.01  # slightly off the walls: a third, unnamed, contribution
    r[1, :, 2] = -0.01  # and slightly slower (w < 0: good)
    everything = MultiObjectiveTeacher(w, PAPER_OBJECTIVES, max_reasons=2, seed=0)
    partial = MultiObjectiveTeacher(w, PAPER_OBJECTIVES, max_reasons=2, mention="reasons",
                                    seed=0)
    full = everything.compare(_query(r))
    some = partial.compare(_query(r))
    assert full.mu == some.mu == 1.0
    assert full.per_objective == (1.0, 1.0, 1.0, 1.0)
    assert some.per_objective == (1.0, 1.0, None, None)
    assert some.text == full.text  # the same words; only the labels differ
    with pytest.raises(ValueError, match="mention"):
        MultiObjectiveTeacher(w, PAPER_OBJECTIVES, mention="some")


@pytest.mark.parametrize("inherit, expected", [(True, (1.0, 0.0, 1.0, 1.0)),
                                               (False, (1.0, 0.0, None, None))])
def test_unmentioned_objectives_inherit_mu_or_are_dropped(inherit, expected):
    env = make_mosaic_env("prefenvs/SocialNavPaper-v0", [0.4, 0.3, -0.2, 0.1])
    model = MOSAIC("MlpPolicy", env, MultiObjectiveTeacher([0.4, 0.3, -0.2, 0.1],
                                                           PAPER_OBJECTIVES),
                   features=PAPER_OBJECTIVES, inherit_mu=inherit, use_text=False,
                   policy_kwargs={"net_arch": [8]}, reward_hidden=(8,), seed=0)
    labels, _ = model._answer_labels(ComparisonAnswer(mu=1.0, per_objective=(1.0, 0.0, None,
                                                                             None)))
    assert labels == expected


def test_inheritance_config_asks_a_partial_teacher_with_and_without_inheritance():
    from pathlib import Path

    import yaml

    from prefenvs.experiments.mosaic import CONDITION_SETTINGS, MosaicAblationConfig

    path = Path(__file__).resolve().parents[3] / "configs" / "mosaic_inheritance.yaml"
    config = MosaicAblationConfig.model_validate(yaml.safe_load(path.read_text()))
    assert config.teacher.mention == "reasons"
    assert config.tasks[0].env_id == "prefenvs/SocialNavPaper-v0"
    assert [CONDITION_SETTINGS[c].get("inherit_mu", config.mosaic.inherit_mu)
            for c in config.conditions] == [True, False]
    assert CONDITION_SETTINGS["weighted_mosaic_literal_variance"]["query_sampling"] == \
        "literal_weighted_variance"
