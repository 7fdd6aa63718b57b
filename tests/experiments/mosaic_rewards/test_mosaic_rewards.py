"""The ``mosaic_rewards`` kind: config, a tiny run, the combined reward, Ω_w's angle."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from oracles.errors import ConfigError
from prefenvs.experiments.config import load_config
from prefenvs.experiments.mosaic_rewards import (
    CombinedReward,
    MosaicRewardsConfig,
    importance,
    omega_angle,
    run_mosaic_rewards,
)
from prefenvs.experiments.mosaic_rewards.cells import ParsedTexts
from prefenvs.experiments.mosaic_rewards.report import read_metrics, read_tests
from prefenvs.experiments.registry import load_experiment_config

ROOT = Path(__file__).resolve().parents[3]
CORRIDOR = {"env_id": "prefenvs/SocialNav-v0", "weights": [0.2, 0.3, 0.3, -0.1, 0.1],
            "behaviours": [{"kind": "random"}]}


def _tiny(tmp_path: Path) -> MosaicRewardsConfig:
    return MosaicRewardsConfig(
        tasks=[CORRIDOR], teachers=["oracle", "mistake", "reasons"], budgets=[6],
        person_minutes=[1.0],
        seeds=[0, 1, 2], pool_seeds=[0],
        pool={"segments_per_behaviour": 24, "heldout_per_behaviour": 12, "segment_len": 10},
        fit={"n_members": 1, "hidden": [8], "max_minibatches": 2, "batch_size": 8},
        replication={"seeds": [3, 4, 5], "pool_seeds": [1]}, workers=1,
        cache_dir=str(tmp_path / "pools"))


def test_committed_config_validates():
    kind, config = load_experiment_config(ROOT / "configs" / "mosaic_rewards.yaml")
    assert kind.name == "mosaic_rewards"
    assert isinstance(config, MosaicRewardsConfig)
    assert config.effect_of_interest == {"spearman": 0.05, "pair_accuracy": 0.05, "epic": 0.05}
    assert config.replication is not None
    assert not set(config.replication.seeds) & set(config.seeds)


@pytest.mark.parametrize("name", ["mosaic_rewards_converged.yaml", "mosaic_rewards_tasks.yaml",
                                  "mosaic_rewards_teachers.yaml",
                                  "mosaic_rewards_mistake_buttonpress.yaml",
                                  "mosaic_rewards_teachers20.yaml",
                                  "mosaic_rewards_mistake_highlights.yaml"])
def test_converged_configs_are_declared_apart(name):
    """A converged run's seeds and pools are none that another MOSAIC tier-1 run used."""
    config = load_config(ROOT / "configs" / name, MosaicRewardsConfig)
    assert config.fit.max_minibatches == 2000 and config.fit.max_epochs >= 2000
    assert config.effect_of_interest["spearman"] == 0.05 and config.replication is not None
    used_seeds: set[int] = set()
    used_pools: set[int] = set()
    for path in (ROOT / "configs").glob("mosaic_rewards*.yaml"):
        if path.name == name:
            continue
        other = load_config(path, MosaicRewardsConfig)
        used_seeds |= set(other.seeds) | set(other.replication.seeds if other.replication
                                             else [])
        used_pools |= set(other.pool_seeds) | set(other.replication.pool_seeds
                                                  if other.replication else [])
    ours = set(config.seeds) | set(config.replication.seeds)
    pools = set(config.pool_seeds) | set(config.replication.pool_seeds)
    assert not ours & used_seeds and not pools & used_pools


def test_config_rejects_bad_keys(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"experiment": "mosaic_rewards", "tasks": [CORRIDOR],
                                    "budgetz": [10]}))
    with pytest.raises(ConfigError, match="budgetz"):
        load_config(path, MosaicRewardsConfig)
    with pytest.raises(ValueError, match=re.escape("replication.seeds must be seeds no claim")):
        MosaicRewardsConfig(tasks=[CORRIDOR], seeds=[0, 1, 2], replication={"seeds": [2, 3, 4]})
    with pytest.raises(ValueError, match="reuses 'mosaic_no_highlights'"):
        MosaicRewardsConfig(tasks=[CORRIDOR], conditions=["preference", "oracle_weights"])
    with pytest.raises(ValueError, match="include 'preference'"):
        MosaicRewardsConfig(tasks=[CORRIDOR], conditions=["mosaic", "mosaic_no_highlights"])


def test_tiny_run_writes_every_file(tmp_path):
    out = run_mosaic_rewards(_tiny(tmp_path), tmp_path / "run", verbose=0)
    for name in ("config.yaml", "metrics.csv", "tests.csv", "table.md", "summary.md",
                 "conclusions.md", "pool_contributions.csv",
                 "replication_claims.csv", "replication_claims.md",
                 "replication/metrics.csv", "replication/tests.csv", "replication/table.md"):
        assert (out / name).is_file(), name
    rows = read_metrics(out / "metrics.csv")
    # 3 seeds x 2 rungs x (7 conditions for oracle and mistake, + no_inheritance under the
    # "reasons" teacher only)
    assert len(rows) == 3 * 2 * (7 + 7 + 8)
    for teacher in ("oracle", "mistake"):
        assert {r["condition"] for r in rows if r["teacher"] == teacher} == {
            "preference", "mosaic_no_highlights", "mosaic", "oracle_weights", "uniform_weights",
            "fitted_weights", "mu_weights"}
    for r in rows:
        assert -1 <= r["spearman"] <= 1 and 0 <= r["pair_accuracy"] <= 1
    oracle = [r for r in rows if r["condition"] == "oracle_weights"]
    assert all(abs(r["omega_angle"]) < 1e-6 for r in oracle)
    minutes = {r["condition"]: r["answers"] for r in rows if r["ladder"] == "minutes"}
    assert minutes["preference"] > minutes["mosaic"]  # a click costs less than a sentence
    for r in rows:  # every ensemble's stop reason and steps: one, or one per objective
        stopped, steps = r["fit_stopped"].split(";"), r["fit_minibatches"].split(";")
        assert len(stopped) == len(steps) == (1 if r["condition"] == "preference" else 5)
        assert set(stopped) <= {"target", "max_epochs", "max_minibatches", "none"}
        assert all(0 <= int(k) <= 2 for k in steps)  # the tiny fit's cap
    tests = read_tests(out / "tests.csv")
    assert {t["family"] for t in tests} == {"primary", "secondary"}
    assert all(t["n"] == 3 for t in tests)


class _PerfectModel:
    """Per-objective rewards equal to the true goodness sign(w_i) r_i of each row."""

    def __init__(self, weights: np.ndarray) -> None:
        self.sign = np.sign(weights)

    def objective_rewards(self, rows: np.ndarray) -> np.ndarray:
        return (rows * self.sign).T  # rows (N, k) hold r itself


def test_oracle_weights_give_w_dot_r():
    w = np.array([0.2, 0.3, 0.3, -0.1, 0.1])
    r = np.random.default_rng(0).normal(size=(50, 5))
    combined = CombinedReward(_PerfectModel(w), importance(w)).predict(r.astype(np.float32))
    np.testing.assert_allclose(combined * np.abs(w).sum(), r @ w, rtol=1e-5, atol=1e-5)


def test_oracle_weights_combine_the_ensembles_members():
    from agents.mosaic.reward import MultiObjectiveReward

    w = np.array([0.6, -0.3, 0.1])
    model = MultiObjectiveReward(4, 3, seed=0, n_members=2, hidden_sizes=(8,))
    rows = np.random.default_rng(1).normal(size=(20, 4)).astype(np.float32)
    by_hand = sum(abs(wi) / np.abs(w).sum() * e.predict(rows, members=True).mean(axis=0)
                  for wi, e in zip(w, model.ensembles, strict=True))
    got = CombinedReward(model, importance(w)).predict(rows)
    np.testing.assert_allclose(got, by_hand, rtol=1e-5, atol=1e-6)
    segs = rows.reshape(5, 4, 4)
    np.testing.assert_allclose(CombinedReward(model, importance(w)).segment_returns(segs)[0],
                               by_hand.reshape(5, 4).sum(axis=1), rtol=1e-5, atol=1e-5)


def test_omega_angle():
    w = [0.2, 0.3, 0.3, -0.1, 0.1]
    assert omega_angle(importance(w), w) == pytest.approx(0.0, abs=1e-6)
    assert omega_angle(3 * importance(w), w) == pytest.approx(0.0, abs=1e-6)
    assert omega_angle([1, 0], [0, 1]) == pytest.approx(90.0)
    assert omega_angle([1, 1], [1, 0]) == pytest.approx(45.0)


def test_parsed_texts_equal_the_offline_parser():
    from agents.common.text import get_parser

    features = ("task", "goal", "humans", "speed", "walls")
    texts = ["I prefer A. B got too close to the people, which I didn't like.",
             "B is better: it drove slower, which I liked."]
    parser = get_parser("offline")
    cached = ParsedTexts(texts + texts[:1], features, parser)
    for t in texts:
        assert cached.parse(t, features) == parser.parse(t, features)
    with pytest.raises(KeyError):
        cached.parse("unseen", features)


def test_mu_weights_recover_the_scales():
    """Objectives whose models are the true goodness at other scales: BT on μ undoes them."""
    from prefenvs.experiments.mosaic_rewards.cells import mu_weights

    class Scaled:
        n_objectives = 2
        scale = np.array([10.0, 0.5])

        def objective_rewards(self, rows: np.ndarray) -> np.ndarray:
            return (rows[:, :2] * self.scale).T

    rng = np.random.default_rng(0)
    seg0, seg1 = rng.normal(size=(2, 400, 5, 2))
    w = np.array([0.5, 0.5])
    mu = (((seg1 - seg0).sum(1) @ w) > 0).astype(float)
    got = mu_weights(Scaled(), seg0, seg1, mu)
    true = w / Scaled.scale
    assert omega_angle(got, true) < 5.0
    assert omega_angle(importance(w), true) > 30.0  # the true importances miss the scales


def test_write_retest_checks_an_earlier_runs_claims_on_a_later_run(tmp_path):
    from prefenvs.experiments.mosaic_rewards.report import TEST_FIELDS, write_retest
    from prefenvs.experiments.runs import write_csv

    def test(cond, verdict, mean, lo, hi, n, metric="spearman"):
        return {"task": "T", "teacher": "noisy", "ladder": "labels", "budget": 100.0,
                "metric": metric, "condition": cond, "baseline": "preference", "n": n,
                "mean_diff": mean, "ci_low": lo, "ci_high": hi, "p": 0.01, "p_tost": 0.5,
                "tost_margin": 0.1, "p_holm": 0.01, "verdict": verdict, "bound": 0.05,
                "family": "primary"}

    earlier, later = tmp_path / "n12", tmp_path / "n20"
    earlier.mkdir(), later.mkdir()
    write_csv(earlier / "tests.csv", [
        test("mosaic", "worse", -0.09, -0.12, -0.05, 12),
        test("mosaic_no_highlights", "equivalent", 0.0, -0.03, 0.03, 12),
        test("oracle_weights", "undecided", 0.02, -0.01, 0.05, 12),       # no claim
        test("mosaic", "worse", -0.2, -0.3, -0.1, 12, metric="epic")],   # other metric
        TEST_FIELDS)
    write_csv(later / "tests.csv", [
        test("mosaic", "undecided", -0.04, -0.07, -0.01, 20),           # same sign, CI off 0
        test("mosaic_no_highlights", "undecided", 0.04, -0.01, 0.09, 20),
        test("oracle_weights", "better", 0.1, 0.06, 0.14, 20)], TEST_FIELDS)
    rows = write_retest(later, earlier)
    assert [(r["condition"], r["claim"], r["other_n"], r["status"]) for r in rows] == [
        ("mosaic", "worse", 20, "held: same sign"),
        ("mosaic_no_highlights", "equivalent", 20, "not replicated")]
    assert (later / "retest_claims.csv").is_file()
    assert "held: same sign" in (later / "retest_claims.md").read_text()


def test_every_teacher_name_has_its_arguments():
    from typing import get_args

    from oracles import MultiObjectiveTeacher
    from prefenvs.experiments.mosaic_rewards.config import TEACHERS, TeacherName

    assert set(get_args(TeacherName)) == set(TEACHERS)
    for name, kwargs in TEACHERS.items():  # each builds the teacher it names
        teacher = MultiObjectiveTeacher([1.0, -1.0], ("a", "b"), **kwargs)
        assert teacher.eps_mistake == kwargs.get("eps_mistake", 0.0), name
    assert TEACHERS["mistake_highlights"]["highlights_follow"] == "labels"
