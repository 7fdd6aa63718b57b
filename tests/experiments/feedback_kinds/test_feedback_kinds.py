"""The feedback_kinds experiment: the person-time model, a tiny run that resumes, measured times."""

import csv
import math

import numpy as np
import pytest

from oracles import LabelStore, Rating, RatingAnswer
from prefenvs.experiments.feedback_kinds import (
    FeedbackKindsConfig,
    KindTimes,
    measured_seconds,
    query_seconds,
    run_feedback_kinds,
)
from prefenvs.experiments.registry import experiment_kind

TINY_LEARNER = {
    "pebble": {"num_interact": 80, "segment_len": 10, "large_batch": 2, "unsup_steps": 100,
               "reward_hidden": [8], "reward_max_epochs": 5},
    "sac": {"learning_starts": 100, "batch_size": 16, "buffer_size": 1000, "net_arch": [8],
            "device": "cpu"},
}
"""PEBBLE and SAC small enough for a 300-step Pendulum run in seconds."""


def test_query_seconds_closed_form():
    t, w = KindTimes(), 2.0
    assert query_seconds("rating", 4, w, t) == pytest.approx(2.0 * 1.02 + 4)
    assert query_seconds("comparison", 4, w, t) == pytest.approx(2 * 2.0 * 1.14 + 6)
    assert query_seconds("text", 4, w, t) == pytest.approx(2 * 2.0 * 1.14 + 6 + 15)
    assert query_seconds("choice", 4, w, t) == pytest.approx(4 * 2.0 * 1.14 + 4 + 2 * 2)
    # a ranking of 4: choices among 4, 3 and 2
    want = 4 * 2.0 * 1.14 + (4 + 2 * 2) + (4 + 2 * math.log2(3)) + 6
    assert query_seconds("ranking", 4, w, t) == pytest.approx(want)
    assert query_seconds("choice", 2, w, t) == pytest.approx(query_seconds("comparison", 2, w, t))
    assert query_seconds("rating", 4, 0.1, t) == pytest.approx(1.0 * 1.02 + 4)  # min_watch


def test_tiny_run_writes_its_table_and_resumes(tmp_path):
    config = FeedbackKindsConfig.model_validate({
        "tasks": [{"env_id": "Pendulum-v1", "rating_range": [-16.2736044, 0.0]}],
        "kinds": ["rating", "ranking"], "budgets": [4], "rounds": 2, "seeds": [0],
        "total_timesteps": 300, "feedback_k": 3, "workers": 1, "eval_episodes": 1,
        **TINY_LEARNER,
    })
    out = run_feedback_kinds(config, tmp_path / "run", verbose=0)
    with (out / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["kind"], int(r["queries"])) for r in rows] == [("rating", 4), ("ranking", 4)]
    assert set(experiment_kind("feedback_kinds").metrics) <= set(rows[0])
    for r in rows:  # a 300-step SAC baseline may not beat random: then NaN, not a number
        sac, rand, ret = (float(r[k]) for k in ("sac_return", "random_return", "eval_return"))
        if sac - rand >= 0.1 * max(abs(sac), abs(rand)):  # normalizer_margin's default
            assert float(r["normalized_return"]) == pytest.approx((ret - rand) / (sac - rand))
        else:
            assert math.isnan(float(r["normalized_return"]))
    assert "| Pendulum-v1 | ranking | 4 | 1 |" in (out / "table.md").read_text()
    assert (out / "normalized_return.png").stat().st_size > 0
    with LabelStore(out / "labels.sqlite", create=False) as store:
        n = store.n_queries
    again = run_feedback_kinds(config, out, verbose=0)  # finished runs are kept as they are
    with LabelStore(again / "labels.sqlite", create=False) as store:
        assert store.n_queries == n
    assert (again / "metrics.csv").read_text() == (out / "metrics.csv").read_text()


def test_measured_seconds_per_kind(tmp_path):
    with LabelStore(tmp_path / "labels.sqlite") as store:
        for i, t in enumerate((100.0, 110.0, 125.0)):
            q = Rating(np.full((3, 2), float(i)), scale=(1, 5))
            store.record_answer(q, RatingAnswer(3), "human:ann", created=t)
        store.record_answer(Rating(np.ones((3, 2)) * 9, scale=(1, 5)), RatingAnswer(1),
                            "scripted-oracle", created=200.0)
    assert measured_seconds(tmp_path / "labels.sqlite") == {"rating": 12.5}


def test_a_person_at_the_terminal_answers_every_segment_kind(tmp_path, monkeypatch, capsys):
    import io
    import sys

    from oracles import ChoiceAnswer, RankingAnswer

    config = FeedbackKindsConfig.model_validate({
        "tasks": [{"env_id": "Pendulum-v1", "rating_range": [-16.2736044, 0.0]}],
        "kinds": ["rating", "choice", "ranking"], "budgets": [4], "rounds": 2, "seeds": [0],
        "total_timesteps": 300, "feedback_k": 3, "eval_episodes": 1,
        "answered_by": "terminal", "labeller": "erin",
        **TINY_LEARNER,
    })
    keys = ["2"] * 4 + ["3"] * 4 + ["3 1 2"] * 4
    monkeypatch.setattr(sys, "stdin", io.StringIO("".join(k + "\n" for k in keys)))
    out = run_feedback_kinds(config, tmp_path / "run", verbose=0)
    printed = capsys.readouterr().out
    assert printed.count("[1] segment of 10 steps") == 4 + 4  # choice and ranking list clips
    with LabelStore(out / "labels.sqlite", create=False) as store:
        answers = store.answers()
        assert {a.teacher for a in answers} == {"human:erin"}
    assert [a.answer for a in answers] == [RatingAnswer(2)] * 4 + [ChoiceAnswer(2)] * 4 + [
        RankingAnswer(tiers=[[2], [0], [1]])] * 4
    assert set(measured_seconds(out / "labels.sqlite")) == {"rating", "choice", "ranking"}
    summary = (out / "summary.md").read_text()  # says who answered, not the scripted preset
    assert "a person at the terminal (labeller `human:erin`)" in summary
    assert "scripted" not in summary.split("- teacher:")[1].splitlines()[0]
    with pytest.raises(ValueError, match="people answer one run at a time"):
        FeedbackKindsConfig.model_validate({**config.model_dump(), "workers": 2})


def _cartpole_rows(rating_shift: float, n: int = 6):
    rng = np.random.default_rng(0)
    rows = []
    for seed in range(n):
        rows.append({"task": "T", "kind": "comparison", "budget": 400, "seed": seed,
                     "normalized_return": 1.0, "person_seconds": 100.0})
        rows.append({"task": "T", "kind": "choice", "budget": 400, "seed": seed,
                     "normalized_return": 1.0, "person_seconds": 150.0})
        rows.append({"task": "T", "kind": "rating", "budget": 400, "seed": seed,
                     "normalized_return": 1.0 + rating_shift + 0.05 * rng.normal(),
                     "person_seconds": 50.0})
    return rows


def test_kind_tests_pair_by_seed_and_conclude_equivalence_at_the_ceiling():
    from prefenvs.experiments.feedback_kinds import kind_tests

    tests = {t["kind"]: t for t in kind_tests(_cartpole_rows(-0.6), bound=0.1)}
    assert set(tests) == {"choice", "rating"}  # comparisons are the baseline
    assert tests["choice"]["verdict"] == "equivalent"  # every seed at 500 with both kinds
    assert tests["rating"]["verdict"] == "worse" and tests["rating"]["mean_diff"] < -0.5
    ps = [tests["choice"]["p"], tests["rating"]["p"]]
    assert tests["rating"]["p_holm"] == pytest.approx(min(1.0, 2 * min(ps)))
    small = kind_tests(_cartpole_rows(-0.6, n=2), bound=0.1)
    assert {t["verdict"] for t in small} == {"n < 3"}


def test_a_known_best_return_normalizes_without_a_baseline(tmp_path):
    from prefenvs.experiments.feedback_kinds import _random_return, _runs

    config = FeedbackKindsConfig.model_validate({
        "tasks": [{"env_id": "Pendulum-v1", "rating_range": [-16.2736044, 0.0],
                   "max_return": 0.0}],
        "kinds": ["comparison"], "budgets": [2], "rounds": 1, "seeds": [0],
        "total_timesteps": 200, "workers": 1, "eval_episodes": 1,
        "pebble": {"num_interact": 100, "segment_len": 10, "large_batch": 2, "unsup_steps": 100,
                   "reward_hidden": [8], "reward_max_epochs": 2},
        "sac": {"learning_starts": 100, "batch_size": 16, "buffer_size": 1000, "net_arch": [8],
                "device": "cpu"},
    })
    assert [run[1] for run in _runs(config)] == ["comparison"]  # no true-reward baseline
    out = run_feedback_kinds(config, tmp_path / "run", verbose=0)
    with (out / "metrics.csv").open() as fh:
        (row,) = list(csv.DictReader(fh))
    rand = _random_return(config.tasks[0], 1, 0)
    assert float(row["random_return"]) == pytest.approx(rand) and float(row["sac_return"]) == 0
    want = (float(row["eval_return"]) - rand) / (0.0 - rand)
    assert float(row["normalized_return"]) == pytest.approx(want)
    assert (out / "tests.csv").is_file() and not (out / "checkpoints" / (
        "Pendulum-v1_sac_b0_seed0")).exists()


def test_answers_for_minutes_fill_the_rung_with_each_kinds_seconds():
    """Each kind's answers at a rung cost the rung's person-time within half an answer."""
    from prefenvs.experiments.feedback_kinds import answers_for_minutes

    t, w = KindTimes(), 2.5  # Pendulum: 50 steps at dt 0.05
    for kind in ("comparison", "rating", "choice", "ranking", "text"):
        for minutes in (1, 6, 30):
            n = answers_for_minutes(kind, minutes, 4, w, t)
            per = query_seconds(kind, 4, w, t)
            assert abs(n * per - 60 * minutes) <= per / 2 + 1e-9
    assert answers_for_minutes("comparison", 6, 4, w, t) == round(360 / (2 * 2.5 * 1.14 + 6))
    assert answers_for_minutes("ranking", 1, 4, 60.0, t) == 1  # never 0 answers (a 5-min one)


def test_a_person_minutes_ladder_pairs_the_kinds_at_equal_person_time(tmp_path):
    """`minutes` runs every kind with the answers that fill the rung; the table and the
    tests pair the kinds at the same minutes, beside the answers ladder; ``rounds`` that do
    not divide a budget still ask all of it."""
    config = FeedbackKindsConfig.model_validate({  # max_return: Pendulum's reward is <= 0; a
        # 300-step SAC baseline need not beat random, and then gives NaN (no pair to test)
        "tasks": [{"env_id": "Pendulum-v1", "rating_range": [-16.2736044, 0.0],
                   "max_return": 0.0}],
        "kinds": ["comparison", "rating"], "budgets": [3], "minutes": [1], "rounds": 2,
        "seeds": [0, 1, 2], "total_timesteps": 300, "workers": 1, "eval_episodes": 1,
        **TINY_LEARNER,
    })
    from prefenvs.experiments.feedback_kinds import answers_for_minutes

    out = run_feedback_kinds(config, tmp_path / "run", verbose=0)
    with (out / "metrics.csv").open() as fh:
        rows = [r for r in csv.DictReader(fh)]
    watch = 1.0  # 10 steps x 0.05 s is below min_watch
    for r in rows:
        want = 3 if r["ladder"] == "labels" else answers_for_minutes(
            r["kind"], 1, 4, watch, KindTimes())
        assert int(r["queries"]) == want, r  # 3 answers in 2 rounds: 2 + 1
        if r["ladder"] == "minutes":
            assert abs(float(r["person_seconds"]) - 60) <= query_seconds(
                r["kind"], 4, watch, KindTimes()) / 2
    assert {(r["kind"], r["ladder"], r["budget"]) for r in rows} == {
        ("comparison", "labels", "3"), ("rating", "labels", "3"),
        ("comparison", "minutes", "1"), ("rating", "minutes", "1")}
    with (out / "tests.csv").open() as fh:
        tests = {(t["ladder"], t["budget"]): t for t in csv.DictReader(fh)}
    assert set(tests) == {("labels", "3"), ("minutes", "1")}
    assert all(t["kind"] == "rating" and t["n"] == "3" for t in tests.values())
    table = (out / "table.md").read_text()
    assert "| Pendulum-v1 | rating | 1 min | 3 |" in table
    assert "| Pendulum-v1 | rating | 3 | 3 |" in table
