"""The runners say when a number means nothing: a normalizer no better than random (guard 1),
and a budget the env steps cannot ask (guard 2)."""

import csv
import math
import re
import warnings

import pytest

from oracles.errors import FeedbackBudgetWarning
from prefenvs.experiments.feedback_kinds import FeedbackKindsConfig, run_feedback_kinds
from prefenvs.experiments.feedback_kinds import runner as feedback_kinds
from prefenvs.experiments.guards import NORMALIZER_MARGIN, Normalizer, RoundSchedule
from prefenvs.experiments.pebble import PebbleConfig, _write_summary

TINY = {
    "pebble": {"num_interact": 80, "segment_len": 10, "large_batch": 2, "unsup_steps": 100,
               "reward_hidden": [8], "reward_max_epochs": 2},
    "sac": {"learning_starts": 100, "batch_size": 16, "buffer_size": 1000, "net_arch": [8],
            "device": "cpu"},
}
"""PEBBLE's rounds at env steps 200 and 280 of a 300-step run (two rounds fit), tiny nets."""


def _loaded(make):
    """``(make(), messages of the FeedbackBudgetWarnings it gave)``."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        made = make()
    return made, [str(w.message) for w in caught
                  if issubclass(w.category, FeedbackBudgetWarning)]


def _budget_warnings(make):
    return _loaded(make)[1]


# ------------------------------------------------------------------ guard 1: the normalizer
def test_a_baseline_worse_than_random_gives_nan_not_a_flipped_sign():
    # the small run of the report: baseline -1672, random -1193, a learner at -1247
    old = (-1247 - -1193) / (-1672 - -1193)
    assert old == pytest.approx(0.113, abs=1e-3)  # what was reported: progress, though worse
    norm = Normalizer(-1672.0, -1193.0)
    assert not norm.valid and math.isnan(norm(-1247.0))
    note = norm.note("Pendulum-v1", "The SAC baseline's mean return")
    assert "Pendulum-v1" in note and "-1672.0" in note and "-1193.0" in note
    assert "normalizer_margin 0.1" in note and "`eval_return`" in note


def test_the_margin_is_a_tenth_of_the_larger_return():
    assert NORMALIZER_MARGIN == 0.1
    assert Normalizer(-1080.0, -1200.0).valid  # beats random by exactly 0.1 x 1200
    assert not Normalizer(-1081.0, -1200.0).valid
    pend = Normalizer(-150.0, -1200.0)  # a SAC that learned Pendulum
    assert pend(-675.0) == pytest.approx(0.5) and pend(-1200.0) == 0 and pend(-150.0) == 1
    assert Normalizer(500.0, 22.0).valid  # CartPole's ceiling: the scale is 500, not 22
    assert Normalizer(5.0, 0.0).valid  # random at 0: any clear gain counts
    assert not Normalizer(0.0, 0.0).valid and math.isnan(Normalizer(0.0, 0.0)(1.0))
    assert Normalizer(-1199.0, -1200.0, margin=0.0).valid  # margin 0: the sign only
    with pytest.raises(ValueError, match="margin must be >= 0"):
        Normalizer(1.0, 0.0, margin=-0.1)


@pytest.fixture(scope="module")
def below_random(tmp_path_factory):
    """A tiny run whose normalizer (max_return -3000) is worse than random Pendulum (~ -1250),
    and whose budget (6 in 3 rounds of 2) gets the 2 rounds that 300 steps hold."""
    data = {
        "tasks": [{"env_id": "Pendulum-v1", "rating_range": [-16.2736044, 0.0],
                   "max_return": -3000.0}],
        "kinds": ["comparison", "rating"], "budgets": [6], "rounds": 3, "seeds": [0],
        "total_timesteps": 300, "workers": 1, "eval_episodes": 1, **TINY,
    }
    config, loaded = _loaded(lambda: FeedbackKindsConfig.model_validate(data))
    out = run_feedback_kinds(config, tmp_path_factory.mktemp("guards") / "run", verbose=0)
    with (out / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    return out, rows, loaded


def test_a_normalizer_below_random_gives_nan_rows_and_says_so(below_random):
    out, rows, _ = below_random
    assert [r["kind"] for r in rows] == ["comparison", "rating"]
    assert all(math.isnan(float(r["normalized_return"])) for r in rows)
    assert all(math.isfinite(float(r["eval_return"])) for r in rows)  # the raw return stays
    rand = float(rows[0]["random_return"])
    assert -3000 < rand  # random actions beat the "best" return
    summary = (out / "summary.md").read_text()
    line = next(x for x in summary.splitlines() if "no normalized return" in x)
    assert "Pendulum-v1" in line and "max_return (-3000.0)" in line and f"({rand:.1f})" in line
    assert "normalizer_margin 0.1" in line and "`eval_return`" in line
    # the report still works: the paired test has no finite pair, so no verdict
    with (out / "tests.csv").open() as fh:
        (test,) = list(csv.DictReader(fh))
    assert test["kind"] == "rating" and test["n"] == "0"
    assert (out / "table.md").is_file() and (out / "normalized_return.png").stat().st_size > 0


# ------------------------------------------------------------- guard 2: budget against steps
def test_the_summary_gives_the_budget_against_the_answers_given(below_random):
    out, rows, loaded = below_random
    assert [int(r["queries"]) for r in rows] == [4, 4]  # 2 rounds of 2, not 6
    summary = (out / "summary.md").read_text()
    assert "## Budget asked against answers given" in summary
    assert "| Pendulum-v1 | comparison | 6 | 6 | 4.0 (4) | 4.0 (4) | **short** |" in summary
    assert "| Pendulum-v1 | rating | 6 | 6 | 4.0 (4) | 4.0 (4) | **short** |" in summary
    # the load warned with the number the runs then asked
    (message,) = loaded
    assert "kinds ['comparison', 'rating'] at budget 6" in message
    assert "rounds 3" in message and "total_timesteps 300" in message
    assert "at most 4 of the 6 queries" in message and "to 360 or more" in message


def test_feedback_kinds_warns_at_load_when_its_steps_cannot_ask_the_budget():
    base = {"tasks": [{"env_id": "Pendulum-v1"}], "kinds": ["comparison"], "rounds": 4,
            "total_timesteps": 1500,
            "pebble": {"unsup_steps": 0, "num_interact": 500}, "sac": {"learning_starts": 1000}}
    # rounds at steps 1000 and 1500: 2 rounds of ceil(12 / 4) = 3 queries
    (message,) = _budget_warnings(lambda: FeedbackKindsConfig.model_validate(
        {**base, "budgets": [12]}))
    assert re.search(r"kinds \['comparison'\] at budget 12 \(rounds 4, reward_batch ceil\(12 "
                     r"/ 4\) = 3", message)
    assert "total_timesteps 1500" in message and "at most 2" in message
    assert "at most 6 of the 12" in message and "to 2500 or more" in message
    assert _budget_warnings(lambda: FeedbackKindsConfig.model_validate(
        {**base, "budgets": [12], "total_timesteps": 2500})) == []
    assert _budget_warnings(lambda: FeedbackKindsConfig.model_validate(
        {**base, "budgets": [6], "rounds": 2})) == []  # 2 rounds of 3 fit


def test_prefppo_rounds_come_before_rollouts():
    # PrefPPO: rounds before rollouts of 32 x 2 = 64 steps, at steps 64, 128, ... (< 256)
    base = {"tasks": [{"env_id": "CartPole-v1"}], "kinds": ["comparison"], "learner": "prefppo",
            "budgets": [12], "rounds": 4, "total_timesteps": 256,
            "pebble": {"unsup_steps": 0, "num_interact": 64}, "ppo": {"n_steps": 32, "n_envs": 2}}
    (message,) = _budget_warnings(lambda: FeedbackKindsConfig.model_validate(base))
    assert "learner prefppo" in message and "at most 3" in message and "to 257 or more" in message
    assert _budget_warnings(lambda: FeedbackKindsConfig.model_validate(
        {**base, "total_timesteps": 257})) == []
    schedule = RoundSchedule.prefppo(unsup_steps=100, num_interact=70, n_steps=32, n_envs=2)
    assert (schedule.first, schedule.every) == (128, 128)


def test_the_minutes_ladder_warns_before_any_training(tmp_path, monkeypatch):
    def no_training(*args, **kwargs):
        raise RuntimeError("trained")

    monkeypatch.setattr(feedback_kinds, "map_runs", no_training)
    config, loaded = _loaded(lambda: FeedbackKindsConfig.model_validate({
        "tasks": [{"env_id": "Pendulum-v1", "seconds_per_step": 0.05}],
        "kinds": ["rating"], "budgets": [5], "minutes": [5], "rounds": 4,
        "total_timesteps": 360, **TINY}))
    # rounds at 200, 280, 360: budget 5 (2 + 2 + 1) fits; 5 minutes of 5.02-s ratings, 60
    # answers in 4 rounds of 15, do not
    assert loaded == []  # the answers of a minutes rung need the envs: the runner warns
    with pytest.warns(FeedbackBudgetWarning, match=r"kind 'rating' at 5 person-minutes"):
        with pytest.raises(RuntimeError, match="trained"):
            run_feedback_kinds(config, tmp_path / "run", verbose=0)


def test_pebble_warns_at_load_when_its_steps_cannot_ask_max_feedback():
    fits = {"total_timesteps": 2000, "pebble": {"max_feedback": 20, "reward_batch": 10,
                                                "unsup_steps": 500, "num_interact": 500},
            "sac": {"learning_starts": 500}}  # rounds at 1000, 1500, 2000
    assert _budget_warnings(lambda: PebbleConfig.model_validate(fits)) == []
    short = {**fits, "pebble": {**fits["pebble"], "max_feedback": 100}}
    (message,) = _budget_warnings(lambda: PebbleConfig.model_validate(short))
    assert "kind 'comparison' at max_feedback 100" in message and "at most 3" in message
    assert "at most 30 of the 100" in message and "total_timesteps 2000" in message


def test_the_pebble_summary_gives_the_budget_against_the_answers(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeedbackBudgetWarning)
        config = PebbleConfig.model_validate({"total_timesteps": 30000, "pebble": {
            "max_feedback": 100, "reward_batch": 10}})  # 5 rounds: 50 of 100
    results = [{"seed": s, "learner": "pebble", "feedback": f, "labeled_feedback": g,
                "seconds": 1.0, "reward_dtype": "float32",
                "rows": [{"timestep": 30000, "eval_return": -300.0}]}
               for s, f, g in [(0, 50, 50), (1, 50, 44)]]
    results.append({"seed": 0, "learner": "sac", "feedback": 0, "labeled_feedback": 0,
                    "seconds": 1.0, "reward_dtype": "true reward",
                    "rows": [{"timestep": 30000, "eval_return": -150.0}]})
    _write_summary(config, results, tmp_path / "summary.md")
    text = (tmp_path / "summary.md").read_text()
    assert ("- budget: 100 queries asked for (10 rounds); asked 50.0 (min 50), answered 47.0 "
            "(min 44) over 2 seeds: **short of the budget**, 30000 env steps hold at most 5 "
            "rounds") in text
