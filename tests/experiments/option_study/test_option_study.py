import csv

import numpy as np
import pytest

from oracles import LabelStore, ReplayTeacher
from oracles.simulated.preference_space import PreferenceSpaceUser
from prefenvs.envs.option_selection.env import OptionSelectionEnv
from prefenvs.experiments.option_study import (
    USER_KINDS,
    OptionSessionConfig,
    RecoveryConfig,
    draw_preferences,
    goal_check,
    preference_recovery,
    run_option_sessions,
    run_session,
)
from prefenvs.experiments.stats import mean_ci

TINY = {"n_evals": 100, "pop_size": 50}


def test_run_session_records_each_execution(small_demo, small_front):
    env = OptionSelectionEnv(small_demo, front_kwargs=small_front, executions=3)
    user = PreferenceSpaceUser([0.2, 0.2, 0.2], temperature=0.05, seed=0)
    records = run_session(env, user, seed=0)
    assert [r.execution for r in records] == [1, 2, 3]
    for r in records:
        np.testing.assert_array_equal(r.executed_point, env.front.preference[r.executed])
        assert len(r.shown) >= 2  # a broad and a refined screen per execution


def test_main_job_writes_run_folder_and_labels_replay(tmp_path):
    config = OptionSessionConfig.model_validate({
        "tasks": [{"source": "synthetic:reach", "n": 50}, {"source": "synthetic:push", "n": 50}],
        "executions": 2, "front": TINY})
    out = run_option_sessions(config, tmp_path, verbose=0)
    for name in ["config.yaml", "summary.md", "sessions.csv", "labels.sqlite",
                 "session_paper_0.png", "session_infogain_1.png"]:
        assert (out / name).stat().st_size > 0, name
    rows = list(csv.DictReader((out / "sessions.csv").open()))
    assert len(rows) == 2 * 2 * 2  # presenters x tasks x executions
    with LabelStore(out / "labels.sqlite") as store:
        assert len(store) == 2 * 2 * 2 * 2  # each execution = a broad and a refined answer
    # the recorded labels replace the simulated user: the paper session replays identically
    from prefenvs.elmap.synthetic import synthetic_demo
    demo = synthetic_demo("reach", n=50, noise=0.002, seed=0)
    env = OptionSelectionEnv(demo, presenter="paper", executions=2,
                             front_kwargs={**TINY, "seed": 0, "algorithm": "nsga2",
                                           "log10_bounds": (-6.0, 6.0)})
    replay = ReplayTeacher(out / "labels.sqlite", teacher="simulated-user/paper")
    records = run_session(env, replay, seed=0, options={"task": "synthetic:reach"})
    expected = [int(r["executed"]) for r in rows if r["presenter"] == "paper"][:2]
    assert [r.executed for r in records] == expected


def test_recovery_small_and_ci():
    config = RecoveryConfig.model_validate({
        "demo": {"n": 50}, "front": TINY, "n_users": 4, "executions": 2, "workers": 1,
        "temperatures": [0.05], "validation_screens": 300, "space": {"min_points": 3}})
    data = preference_recovery(config, verbose=0)
    assert set(data["results"]) == {(k, 0.05) for k in USER_KINDS}
    for cell in data["results"].values():
        for presenter in ("paper", "infogain"):
            res = cell[presenter]
            assert res["error"].shape == (4, 2)
            assert np.all(res["error"] >= 0) and np.all(res["regret"] >= -1e-12)
    # on-front users have p* at a front point: their error_front is their error
    on = data["results"][("on_front", 0.05)]["paper"]
    np.testing.assert_allclose(on["error_front"], on["error"])
    v = data["validation"]
    assert 0 <= v["dominated_rate"] <= 1
    mean, half = mean_ci(np.array([[1.0], [2.0], [3.0]]))
    np.testing.assert_allclose(mean, 2.0)
    np.testing.assert_allclose(half, 4.302652729911275 * 1.0 / np.sqrt(3))  # t(0.975, 2)


def test_user_kinds_draw_where_they_say(rng):
    front = rng.uniform(0, 1, (7, 3))
    on = draw_preferences("on_front", front, 50, 0.05, rng)
    assert all(any(np.array_equal(p, f) for f in front) for p in on)
    near = draw_preferences("near_front", front, 200, 0.05, rng)
    gap = np.linalg.norm(near[:, None] - front[None], axis=2).min(axis=1)
    assert np.all((near >= 0) & (near <= 1)) and 0 < np.median(gap) < 0.2
    uni = draw_preferences("uniform", front, 4000, 0.05, rng)
    np.testing.assert_allclose(uni.mean(axis=0), 0.5, atol=0.02)
    with pytest.raises(ValueError, match="user kind must be one of"):
        draw_preferences("drifting", front, 3, 0.05, rng)


def test_goal_check_by_hand():
    def row(p, e, err, ci=0.01):
        return {"presenter": p, "execution": e, "error": err, "error_ci95": ci}
    table = [row("paper", 1, 0.3), row("paper", 2, 0.2), row("paper", 3, 0.1),
             row("ours", 1, 0.25), row("ours", 2, 0.1), row("ours", 3, 0.105)]
    g = goal_check(table, "ours")
    assert g == {"never_worse": False, "never_significantly_worse": True, "match_at": 2,
                 "match_within_2": True}
