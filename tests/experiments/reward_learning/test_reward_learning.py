"""The reward_learning experiment: pools (disjoint, cached, reproducible), scores, statistics,
and a tiny run end to end that resumes."""

from __future__ import annotations

import csv
import itertools
import json

import numpy as np
import pytest

from prefenvs.experiments.registry import experiment_kind
from prefenvs.experiments.reward_learning import RewardLearningConfig, pair_accuracy
from prefenvs.experiments.reward_learning import pools as segment_pools
from prefenvs.experiments.reward_learning.pools import (
    BehaviourConfig,
    PoolSettings,
    load_pool,
    make_pool,
)
from prefenvs.experiments.reward_learning.report import (
    holm,
    paired_tests,
    read_metrics,
    reward_learning_table,
)

PENDULUM = {"env_id": "Pendulum-v1", "rating_range": [-16.2736044, 0.0],
            "behaviours": [{"kind": "random"}, {"kind": "sac", "steps": 150}]}
POOL = {"segments_per_behaviour": 12, "heldout_per_behaviour": 6, "segment_len": 10,
        "sac_learning_starts": 130, "sac_batch_size": 32, "sac_net_arch": [16]}


def _tiny(**extra):
    return RewardLearningConfig.model_validate({
        "tasks": [PENDULUM], "teachers": ["oracle"], "budgets": [4, 12],
        "person_minutes": [0.5], "seeds": [0, 1, 2], "pool": POOL,
        "reward": {"hidden": [16], "max_epochs": 10}, "epic": {"transitions": 60,
                                                               "mean_samples": 8},
        "workers": 1, **extra})


def test_held_out_pool_is_disjoint_and_the_cache_reproduces_from_the_seed(tmp_path,
                                                                           monkeypatch):
    behaviours = [BehaviourConfig(kind="random"), BehaviourConfig(kind="sac", steps=150)]
    settings = PoolSettings(**POOL)
    train, held = make_pool("Pendulum-v1", behaviours, settings)
    assert train["obs"].shape == (24, 10, 3) and held["obs"].shape == (12, 10, 3)
    assert set(np.unique(train["behaviour"])) == {0, 1} == set(np.unique(held["behaviour"]))
    rows = {tuple(r) for r in train["obs"].reshape(-1, 3)}
    assert not any(tuple(r) in rows for r in held["obs"].reshape(-1, 3))
    # consecutive steps of a segment are one transition apart
    np.testing.assert_array_equal(train["obs"][:, 1:], train["next_obs"][:, :-1])

    a_train, a_held, path = load_pool(tmp_path / "a", "Pendulum-v1", behaviours, settings)
    for key in segment_pools.POOL_KEYS:
        np.testing.assert_array_equal(a_train[key], train[key])
        np.testing.assert_array_equal(a_held[key], held[key])
    other, _ = make_pool("Pendulum-v1", behaviours[:1], settings.model_copy(update={"seed": 1}))
    assert not np.array_equal(other["obs"], train["obs"][:12])

    def no_remake(*args, **kwargs):
        raise AssertionError("a cached pool was made again")

    monkeypatch.setattr(segment_pools, "make_pool", no_remake)
    again, _, path2 = load_pool(tmp_path / "a", "Pendulum-v1", behaviours, settings)
    assert path2 == path
    np.testing.assert_array_equal(again["rewards"], train["rewards"])


def test_pair_accuracy_counts_pairs_like_a_loop():
    rng = np.random.default_rng(0)
    true = np.round(rng.normal(size=15), 1)  # some ties in the truth
    pred = np.round(rng.normal(size=15), 1) + 0.5 * true
    good = total = 0.0
    for i, j in itertools.combinations(range(15), 2):
        if true[i] == true[j]:
            continue
        total += 1
        dp = pred[i] - pred[j]
        good += 0.5 if dp == 0 else float(np.sign(dp) == np.sign(true[i] - true[j]))
    assert pair_accuracy(pred, true) == pytest.approx(good / total)


def test_holm_matches_the_step_down_by_hand():
    assert holm([0.01, 0.04, 0.03, float("nan")])[:3] == pytest.approx([0.03, 0.06, 0.06])
    assert np.isnan(holm([0.01, float("nan")])[1])


def _rows(diff: float, n: int, noise: float = 0.01):
    rng = np.random.default_rng(1)
    out = []
    for seed in range(n):
        base = 0.5 + 0.1 * rng.normal()
        for kind, v in (("comparison", base), ("rating", base + diff + noise * rng.normal())):
            out.append({"task": "T", "teacher": "oracle", "ladder": "labels", "budget": 10.0,
                        "kind": kind, "seed": seed, "answers": 10, "person_seconds": 60.0,
                        "pair_accuracy": v, "spearman": v, "epic": 1 - v})
    return out


def test_paired_tests_tell_apart_show_equivalence_and_refuse_n_below_3():
    verdict = {t["metric"]: t["verdict"] for t in paired_tests(_rows(0.2, 20))}
    assert verdict == {"pair_accuracy": "better", "spearman": "better", "epic": "better"}
    same = paired_tests(_rows(0.0, 20))
    assert {t["verdict"] for t in same} == {"equivalent"}
    assert all(t["p_tost"] < 0.05 for t in same)
    small = paired_tests(_rows(0.2, 2))
    assert {t["verdict"] for t in small} == {"n < 3"} and all(np.isnan(t["p"]) for t in small)
    table = reward_learning_table(_rows(0.2, 2), small)
    assert "n = 2 < 3: no CI" in table and "[" not in table.split("\n", 2)[2]


def test_a_real_but_small_difference_is_negligible_not_better():
    """The 0.004 gap a review found called "better": told apart, and inside the bound."""
    tests = paired_tests(_rows(0.004, 20, noise=0.001), effects=0.05)
    assert {t["verdict"] for t in tests} == {"negligible"}
    assert all(t["p_holm"] < 0.05 and t["p_tost"] < 0.05 for t in tests)
    # the bound is the declared one, per metric, and recorded in every row
    per_metric = paired_tests(_rows(0.004, 20, noise=0.001),
                              effects={"pair_accuracy": 0.05, "spearman": 0.001, "epic": 0.05})
    assert {t["metric"]: t["verdict"] for t in per_metric}["spearman"] == "better"
    assert {t["metric"]: t["bound"] for t in per_metric}["spearman"] == 0.001


def test_one_holm_family_is_the_declared_metrics_the_rest_are_secondary():
    rows = _rows(0.2, 10)
    tests = paired_tests(rows, family=("spearman",))
    assert {t["metric"]: t["family"] for t in tests} == {
        "spearman": "primary", "pair_accuracy": "secondary", "epic": "secondary"}
    both = paired_tests(rows, family=("spearman", "epic"))
    p = {t["metric"]: t["p"] for t in both}
    lo, hi = sorted((p["spearman"], p["epic"]))
    # a family of two, by Holm's definition: the smaller p times 2, then the larger
    assert sorted(t["p_holm"] for t in both if t["family"] == "primary") == pytest.approx(
        [min(1.0, 2 * lo), max(min(1.0, 2 * lo), hi)])


def test_conclusions_name_only_better_and_worse_differences():
    from prefenvs.experiments.reward_learning.report import conclusions

    oracle = _rows(0.2, 10)
    noisy = [{**r, "teacher": "noisy"} for r in _rows(-0.2, 10)]
    (line,) = conclusions(paired_tests(oracle + noisy))
    assert "oracle: rating better at 10" in line and "noisy: rating worse at 10" in line
    assert "smallest difference of interest +-0.05" in line
    small = [{**r, "teacher": "noisy"} for r in _rows(0.004, 20, noise=0.001)]
    (line,) = conclusions(paired_tests(small))
    assert "noisy: no kind better or worse (of 1 cells: 1 negligible" in line


def test_tiny_run_end_to_end_writes_its_files_and_resumes(tmp_path):
    kind = experiment_kind("reward_learning")
    config = _tiny()
    out = kind.runner(config, tmp_path / "run", 0)
    with (out / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    # 4 kinds x 3 seeds cells, each 2 label budgets + the minutes one
    assert len(rows) == 4 * 3 * 3
    assert {r["kind"] for r in rows} == {"comparison", "rating", "choice", "ranking"}
    for r in rows:
        assert 0 <= float(r["pair_accuracy"]) <= 1 and -1 <= float(r["spearman"]) <= 1
        assert 0 <= float(r["epic"]) <= 1
    minutes = [r for r in rows if r["ladder"] == "minutes"]
    # equal person-time: the rating (one segment, 4 s) gets more answers than the ranking
    n = {r["kind"]: int(r["answers"]) for r in minutes if r["seed"] == "0"}
    assert n["rating"] > n["comparison"] > n["ranking"]
    assert all(float(r["person_seconds"]) <= 30.0 + 1e-9 for r in minutes)
    with (out / "tests.csv").open() as fh:
        tests = list(csv.DictReader(fh))
    assert len(tests) == 3 * 3 * 3  # budgets x other kinds x metrics
    assert {t["verdict"] for t in tests} <= {"better", "worse", "equivalent", "undecided"}
    for f in ("table.md", "reward_quality.png", "summary.md", "config.yaml"):
        assert (out / f).is_file()
    assert "## Conclusions" in (out / "summary.md").read_text()

    cells = sorted((out / "cells").glob("*.json"))
    assert len(cells) == 12
    kept = cells[1].stat().st_mtime_ns
    first = json.loads(cells[0].read_text())
    cells[0].unlink()
    kind.runner(config, out, 0)  # resumes: only the missing cell is fitted again
    assert cells[1].stat().st_mtime_ns == kept
    again = json.loads(cells[0].read_text())
    for a, b in zip(first, again, strict=True):
        assert a["spearman"] == pytest.approx(b["spearman"], abs=1e-6)


def test_text_is_learned_on_a_multi_objective_task_for_the_teachers_that_write_it(tmp_path):
    corridor = {"env_id": "prefenvs/SocialNav-v0", "weights": [0.3, 0.3, 0.2, 0.1, 0.1],
                "behaviours": [{"kind": "random"}], "kinds": ["comparison", "text"]}
    config = _tiny(tasks=[corridor], kinds=["comparison", "rating", "text"],
                   teachers=["oracle", "mistake"], person_minutes=[1.0])
    out = experiment_kind("reward_learning").runner(config, tmp_path / "run", 0)
    with (out / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert {r["kind"] for r in rows} == {"comparison", "text"}  # the task's own kinds
    for bad, match in (({**corridor, "kinds": ["ranking"]}, "not among the config's kinds"),
                       ({**corridor, "kinds": ["rating", "text"]}, "must include 'comparison'")):
        with pytest.raises(ValueError, match=match):
            _tiny(tasks=[bad], kinds=["comparison", "rating", "text"])
    text = [r for r in rows if r["kind"] == "text"]
    # MultiObjectiveTeacher has no mistake preset: text only with the oracle
    assert {r["teacher"] for r in text} == {"oracle"} and len(text) == 3 * 3
    assert all(0 <= float(r["pair_accuracy"]) <= 1 for r in text)
    assert all(np.isnan(float(r["epic"])) for r in rows)  # no closed-form corridor reward
    minutes = {r["kind"]: int(r["answers"]) for r in rows
               if r["ladder"] == "minutes" and r["seed"] == "0" and r["teacher"] == "oracle"}
    assert minutes["text"] < minutes["comparison"]  # typing costs time


def test_a_task_asks_its_own_teachers(tmp_path):
    task = {**PENDULUM, "behaviours": [{"kind": "random"}], "teachers": ["mistake", "skip"]}
    config = _tiny(tasks=[task], kinds=["comparison"], teachers=["oracle"], budgets=[6],
                   person_minutes=[])
    out = experiment_kind("reward_learning").runner(config, tmp_path / "run", 0)
    rows = read_metrics(out / "metrics.csv")
    assert sorted({r["teacher"] for r in rows}) == ["mistake", "skip"] and len(rows) == 2 * 3
    # one figure per teacher: the first with rows is the main one, each other one its own
    assert (out / "reward_quality.png").is_file() and (out / "reward_quality_skip.png").is_file()
    assert not (out / "reward_quality_mistake.png").exists()
    assert "`reward_quality_skip.png`" in (out / "summary.md").read_text()


def test_config_errors_are_named():
    with pytest.raises(ValueError, match="comparison"):
        _tiny(kinds=["rating", "ranking"])
    with pytest.raises(ValueError, match="budgets"):
        _tiny(budgets=[0])


@pytest.mark.parametrize("folder", ["reward_learning", "reward_learning_ladder"])
def test_committed_results_regenerate_the_docs_table_and_conclusions(folder):
    """The docs' table and conclusions are generated from the committed CSV (and agree)."""
    from pathlib import Path

    from prefenvs.experiments.config import read_yaml
    from prefenvs.experiments.reward_learning.report import conclusions

    root = Path(__file__).resolve().parents[3]
    results = root / "docs" / "results" / folder
    config = RewardLearningConfig.model_validate(read_yaml(results / "config.yaml"))
    rows = read_metrics(results / "metrics.csv")
    tests = paired_tests(rows, config.alpha, config.effect_of_interest, config.family)
    assert (results / "table.md").read_text() == reward_learning_table(rows, tests)
    with (results / "tests.csv").open() as fh:
        saved = list(csv.DictReader(fh))
    assert [t["verdict"] for t in saved] == [t["verdict"] for t in tests]
    included = (results / "conclusions.md").read_text()
    for line in conclusions(tests):
        assert line in included
