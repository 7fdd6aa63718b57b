"""reward_learning records whether each fit converged: ``train_accuracy``, ``val_accuracy``,
``fit_stopped`` and ``minibatches`` in ``metrics.csv``, from a tiny run end to end."""

from __future__ import annotations

import csv
import inspect
import math
from pathlib import Path

import pytest

from agents.common.reward_models import MIN_VALIDATION_ANSWERS, RewardEnsemble
from prefenvs.experiments.reward_learning import (
    RewardLearningConfig,
    RewardSettings,
    run_reward_learning,
)
from prefenvs.experiments.reward_learning.report import FIELDS, read_metrics

NEW = ("train_accuracy", "val_accuracy", "fit_stopped", "minibatches")
BUDGETS = [10, 100]  # 100 x 0.2 = 20 held out: the smallest split


def _config(**reward) -> RewardLearningConfig:
    return RewardLearningConfig.model_validate({
        "tasks": [{"env_id": "Pendulum-v1", "rating_range": [-16.2736044, 0.0],
                   "behaviours": [{"kind": "random"}]}],
        "kinds": ["comparison", "choice"], "teachers": ["oracle"], "budgets": BUDGETS,
        "person_minutes": [], "seeds": [0, 1, 2],
        "pool": {"segments_per_behaviour": 20, "heldout_per_behaviour": 10, "segment_len": 10},
        "reward": {"hidden": [8], "n_members": 2, **reward},
        "epic": {"transitions": 40, "mean_samples": 8}, "workers": 1})


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "metrics.csv").open() as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("convergence")
    cache = str(base / "pools")  # one pool for both runs
    return {
        "capped": run_reward_learning(
            _config(max_minibatches=1).model_copy(update={"cache_dir": cache}),
            base / "capped", 0),
        "free": run_reward_learning(
            _config(max_minibatches=100_000, max_epochs=3000, lr=1e-2, patience=5,
                    validation_fraction=0.2)
            .model_copy(update={"cache_dir": cache}), base / "free", 0),
    }


def test_metrics_have_the_fit_columns_and_read_back_typed(runs):
    for out in runs.values():
        rows = _rows(out)
        assert list(rows[0]) == FIELDS and set(NEW) <= set(FIELDS)
        assert len(rows) == 2 * 3 * len(BUDGETS)  # kinds x seeds x budgets
        typed = read_metrics(out / "metrics.csv")
        assert all(isinstance(r["fit_stopped"], str) for r in typed)
        assert all(0.0 <= r["train_accuracy"] <= 1.0 for r in typed)


def test_a_cap_of_one_minibatch_caps_every_fit(runs):
    rows = read_metrics(runs["capped"] / "metrics.csv")
    assert {r["fit_stopped"] for r in rows} == {"max_minibatches"}
    assert {r["minibatches"] for r in rows} == {1.0}  # one fit per row, one step


def test_a_generous_cap_leaves_no_fit_capped(runs):
    rows = read_metrics(runs["free"] / "metrics.csv")
    assert {r["fit_stopped"] for r in rows} <= {"validation", "target"}
    assert all(r["minibatches"] > 1 for r in rows)
    # the 100-answer fits hold MIN_VALIDATION_ANSWERS out, the 10-answer ones are fitted whole
    for r in rows:
        split = round(0.2 * r["labels"]) >= MIN_VALIDATION_ANSWERS
        assert split == (r["budget"] == 100)
        assert 0.0 <= r["val_accuracy"] <= 1.0 if split else math.isnan(r["val_accuracy"])


def test_old_metrics_without_the_columns_still_read():
    root = Path(__file__).resolve().parents[3]
    old = root / "docs" / "results" / "reward_learning_ladder" / "metrics.csv"
    if not old.is_file():
        pytest.skip(f"no committed {old}")
    with old.open() as fh:
        header = next(csv.reader(fh))
    rows = read_metrics(old)
    assert rows and set(rows[0]) == set(header)
    assert "fit_stopped" not in header or all(isinstance(r["fit_stopped"], str) for r in rows)
    assert all(math.isnan(r["train_accuracy"]) or 0 <= r["train_accuracy"] <= 1 for r in rows)


def test_patience_default_is_the_ensembles():
    for method in (RewardEnsemble.train, RewardEnsemble.train_feedback):
        params = inspect.signature(method).parameters
        assert RewardSettings().patience == params["patience"].default
        assert params["validation_fraction"].default == RewardSettings().validation_fraction
