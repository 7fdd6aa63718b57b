"""The preference-recovery digest (docs/skill_model.md's table) and the committed run behind it."""

from pathlib import Path

import numpy as np
import pytest

from prefenvs.experiments.option_study.recovery import (
    read_recovery_table,
    recovery_digest,
    recovery_table,
)
from prefenvs.experiments.runs import read_csv_typed

ROOT = Path(__file__).resolve().parents[3]
RUN = ROOT / "docs" / "results" / "preference_recovery_users40"


def test_the_digest_picks_each_presenters_means_at_the_executions_asked():
    rng = np.random.default_rng(0)
    errors = {p: rng.uniform(0, 1, (6, 3)) for p in ("paper", "infogain")}  # 6 users, 3 execs
    results = {("uniform", 0.05): {p: {"error": e, "error_front": e / 2, "regret": e / 4}
                                   for p, e in errors.items()}}
    (row,) = recovery_digest(recovery_table(results),
                             columns={"error": (1, 3, 5), "error_front": (3,)})
    assert row["user_kind"] == "uniform" and row["temperature"] == 0.05
    assert "paper error 5" not in row  # the run stopped at 3 executions
    for presenter, e in errors.items():
        assert row[f"{presenter} error 1"] == pytest.approx(e[:, 0].mean())
        assert row[f"{presenter} error 3"] == pytest.approx(e[:, 2].mean())
        assert row[f"{presenter} error_front 3"] == pytest.approx(e[:, 2].mean() / 2)
        assert f"{presenter} error_front 1" not in row


def test_the_committed_digest_is_what_its_recovery_csv_gives():
    table = read_recovery_table(RUN / "recovery.csv")
    committed = read_csv_typed(RUN / "digest.csv", ints=set(), text={"user_kind"})
    remade = recovery_digest(table)
    assert [list(r) for r in committed] == [list(r) for r in remade]
    for old, new in zip(committed, remade, strict=True):
        assert old.pop("user_kind") == new.pop("user_kind")
        assert old == pytest.approx(new, rel=1e-12)
    assert {r["n"] for r in table} == {40}
