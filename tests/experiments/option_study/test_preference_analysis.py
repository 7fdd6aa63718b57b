"""The preference analysis: a shift that is there is found, none where there is none; the
statistics against hand computations; selections read back from a label store."""

import csv

import numpy as np
import pytest
from scipy import stats

from oracles import LabelStore, PreferenceSpaceUser, RecordingTeacher
from prefenvs.envs.option_selection.env import OptionSelectionEnv
from prefenvs.experiments.option_study import run_session
from prefenvs.experiments.option_study.analysis import (
    OBJECTIVES,
    PreferenceAnalysisConfig,
    Selections,
    analyze,
    counterbalanced_orders,
    selections_from_store,
    separability,
    simulate_selections,
)
from prefenvs.experiments.option_study.tables import analysis_tables
from prefenvs.resources import find_config


def population(rng, shift, users=12, per_task=8):
    points = {}
    for u in range(users):
        p = rng.uniform(0.2, 0.6, 3)
        points[(f"u{u}", "a")] = np.clip(p + rng.normal(0, 0.05, (per_task, 3)), 0, 1)
        points[(f"u{u}", "b")] = np.clip(p + shift + rng.normal(0, 0.05, (per_task, 3)), 0, 1)
    return Selections(points, ["a", "b"])


def test_a_shift_is_found_where_there_is_one_and_not_where_there_is_none(rng):
    shifted = analyze(population(rng, np.array([0.0, 0.0, 0.3])))
    assert shifted["paired_p"][2] < 1e-6 and shifted["users_differing"][2] == 12
    assert shifted["separability"].mean() > 0.9
    assert shifted["gap_mean"][2] == pytest.approx(0.3, abs=0.03)
    none = analyze(population(rng, np.zeros(3)))
    assert np.all(none["paired_p"] > 0.05)
    assert none["users_differing"].sum() <= 4  # ~5 % of 36 tests by chance
    assert 0.3 < none["separability"].mean() < 0.7


def test_statistics_by_hand(rng):
    sel = population(rng, np.array([0.1, 0.0, 0.0]), users=5, per_task=4)
    res = analyze(sel)
    m = {t: np.stack([sel.points[(u, t)].mean(axis=0) for u in sel.users]) for t in "ab"}
    d = m["a"] - m["b"]
    t_by_hand = d.mean(axis=0) / (d.std(axis=0, ddof=1) / np.sqrt(5))
    np.testing.assert_allclose(res["paired_t"], t_by_hand)
    np.testing.assert_allclose(res["gap_max"], np.abs(d).max(axis=0))
    half = stats.t.ppf(0.975, 4) * d.std(axis=0, ddof=1) / np.sqrt(5)  # second - first = -d
    np.testing.assert_allclose(res["change"], -d.mean(axis=0))
    np.testing.assert_allclose(res["change_ci"], half)
    pts = np.vstack([sel.points[(u, "a")] for u in sel.users])
    np.testing.assert_allclose(res["covariances"]["a"], np.cov(pts.T))
    u0 = sel.users[0]
    dist = np.linalg.norm(sel.points[(u0, "a")][:, None] - sel.points[(u0, "b")][None], axis=2)
    np.testing.assert_allclose(res["distances"][0], [dist.min(), dist.max(), dist.mean()])
    assert separability(np.zeros((4, 3)), np.zeros((4, 3))) == 0.5


def test_selections_from_a_recorded_session(tmp_path, small_demo, small_front):
    env = OptionSelectionEnv(small_demo, presenter="paper", executions=3,
                             front_kwargs=small_front, min_points=3)
    with LabelStore(tmp_path / "l.sqlite") as store:
        for t in ("a", "b"):
            user = PreferenceSpaceUser([0.2, 0.4, 0.1], temperature=0.05, seed=0)
            records = run_session(env, RecordingTeacher(user, store, teacher_id="sim"),
                                  seed=0, options={"task": t})
        sel = selections_from_store(store)
    assert sel.tasks == ["a", "b"] and sel.users == ["sim"]
    np.testing.assert_array_equal(sel.points[("sim", "b")],
                                  np.stack([r.executed_point for r in records]))


def test_the_default_design_is_the_papers():
    """20 users, two of the three tasks each in a counterbalanced order, five executions."""
    for config in (PreferenceAnalysisConfig(), PreferenceAnalysisConfig.model_validate(
            __import__("yaml").safe_load(find_config("preference_analysis.yaml").read_text()))):
        assert (config.n_users, len(config.tasks), config.tasks_per_user, config.executions) \
            == (20, 3, 2, 5)
        assert config.space.key_points == "paper"
    with pytest.raises(ValueError, match="tasks_per_user"):
        PreferenceAnalysisConfig(tasks_per_user=4)


def test_orders_are_counterbalanced():
    tasks = ["pick", "push", "erase"]
    orders = counterbalanced_orders(20, tasks, 2)
    assert all(len(set(o)) == 2 and set(o) <= set(tasks) for o in orders)
    counts = {o: orders.count(o) for o in set(orders)}
    assert len(counts) == 6 and sorted(counts.values()) == [3, 3, 3, 3, 4, 4]
    for position in (0, 1):  # every task first (and second) about equally often
        per_task = [sum(o[position] == t for o in orders) for t in tasks]
        assert max(per_task) - min(per_task) <= 1
    assert counterbalanced_orders(4, tasks, 3)[0] == tuple(tasks)  # everyone does every task
    with pytest.raises(ValueError, match="per_user must be in"):
        counterbalanced_orders(4, tasks, 4)


def two_of_three(rng, shift, users=12, per_task=5):
    """Users doing two of three tasks; ``shift`` added to p* in each user's second task."""
    tasks = ["a", "b", "c"]
    orders = counterbalanced_orders(users, tasks, 2)
    points = {}
    for u, order in enumerate(orders):
        p = rng.uniform(0.2, 0.6, 3)
        for k, t in enumerate(order):
            points[(f"u{u}", t)] = np.clip(p + (shift if k else 0)
                                           + rng.normal(0, 0.05, (per_task, 3)), 0, 1)
    return Selections(points, tasks, {f"u{u}": list(o) for u, o in enumerate(orders)})


def test_two_of_three_design_statistics_by_hand(rng):
    sel = two_of_three(rng, np.array([0.0, 0.0, 0.3]))
    res = analyze(sel)
    assert len(res["users"]) == 12
    # the shift lives in each user's second task, whatever the task: found there
    assert res["users_differing"][2] >= 10 and res["paired_p"][2] < 1e-6
    assert res["separability"].mean() > 0.85
    for t in "abc":
        pts = [(u, v) for (u, task), v in sel.points.items() if task == t]
        brute = max(np.linalg.norm(x - y) for i, (ua, a) in enumerate(pts)
                    for ub, b in pts[i + 1:] if ua != ub for x in a for y in b)
        assert res["max_distance"][t] == pytest.approx(brute)
        allpts = np.vstack([v for _, v in pts])
        np.testing.assert_allclose(res["covariances"][t], np.cov(allpts.T))
    a = np.vstack([v for (_, t), v in sel.points.items() if t == "a"])
    b = np.vstack([v for (_, t), v in sel.points.items() if t == "b"])
    va, vb = a.var(axis=0, ddof=1) / len(a), b.var(axis=0, ddof=1) / len(b)
    np.testing.assert_allclose(res["task_tests"][("a", "b")][0],
                               (a.mean(axis=0) - b.mean(axis=0)) / np.sqrt(va + vb))
    u = "u4"  # order (b, a): its first task is b
    assert sel.order(u) == ["b", "a"]
    first, second = sel.points[(u, "b")], sel.points[(u, "a")]
    d = np.linalg.norm(first[:, None] - second[None], axis=2)
    np.testing.assert_allclose(res["distances"][res["users"].index(u)],
                               [d.min(), d.max(), d.mean()])


def test_simulated_design_has_each_user_do_two_tasks_in_their_order(tmp_path, small_front):
    config = PreferenceAnalysisConfig(
        tasks=[{"source": "synthetic:reach", "n": 40}, {"source": "synthetic:push", "n": 40},
               {"source": "synthetic:press", "n": 40}],
        front=small_front, n_users=6, executions=2, space={"min_points": 3})
    with LabelStore(tmp_path / "l.sqlite") as store:
        sel = simulate_selections(config, config.populations[1], store)
        recorded = selections_from_store(store)
    orders = counterbalanced_orders(6, ["task-0", "task-1", "task-2"], 2)
    assert [tuple(sel.order(f"none/user-{u}")) for u in range(6)] == orders
    assert all(len(v) == 2 for v in sel.points.values()) and len(sel.points) == 12
    assert [recorded.order(f"none/user-{u}") for u in range(6)] == [list(o) for o in orders]


def test_the_tables_hold_the_analysis_beside_the_papers_numbers(rng):
    sel = two_of_three(rng, np.array([0.0, 0.0, 0.3]))
    res = analyze(sel)
    tables = analysis_tables({"p": res}, {"p": [0.0, 0.0, 0.3]},
                             ["pick & place", "pushing", None])
    means = {r["task"]: r for r in tables["means.csv"]}
    assert list(means) == ["a (pick & place)", "b (pushing)", "c", "overall"]
    assert [means["c"][o] for o in OBJECTIVES] == pytest.approx(res["means"]["c"])
    assert [means["b (pushing)"][f"paper {o}"] for o in OBJECTIVES] == [0.27, 0.48, 0.10]
    assert means["c"]["paper SSE"] is None                      # no paper task: no number
    assert means["overall"]["paper SMT"] == 0.11
    cov = [r for r in tables["covariances.csv"] if r["task"] == "overall"]
    np.testing.assert_allclose([[r[o] for o in OBJECTIVES] for r in cov],
                               np.cov(np.vstack(list(sel.points.values())).T))
    # the paper gives only the overall variances: the diagonal, nothing beside it
    assert [[r[f"paper {o}"] for o in OBJECTIVES] for r in cov] == [
        [0.088, None, None], [None, 0.071, None], [None, None, 0.010]]
    spread = {r["task"]: r for r in tables["spread.csv"]}
    assert spread["a (pick & place)"]["max distance across users"] == res["max_distance"]["a"]
    assert spread["a (pick & place)"]["paper max distance"] == 1.33
    assert spread["c"]["users"] == 8 and spread["c"]["selections"] == 40  # 8 of 12 users do c
    assert spread["c"]["distinct selections"] == 40                      # noisy: all differ
    tests = {r["tasks"]: r for r in tables["task_tests.csv"]}
    ab = tests["a (pick & place) vs b (pushing)"]
    assert [ab[f"paper {o}"] for o in OBJECTIVES] == ["n.s.", "n.s.", "p < 0.05"]
    assert [ab[f"p {o}"] for o in OBJECTIVES] == pytest.approx(res["task_tests"][("a", "b")][1])
    assert tests["a (pick & place) vs c"]["paper ANG"] is None
    first_second = tables["first_second.csv"]
    assert [r["users with p < 0.05"] for r in first_second] == list(res["users_differing"])
    assert [r["paper users"] for r in first_second] == [7, 6, 7]
    assert first_second[2]["simulated shift of p*"] == 0.3
    smt = first_second[2]
    assert smt["95 % CI low"] < smt["mean change (second - first)"] < smt["95 % CI high"]
    assert smt["95 % CI low"] < 0.3 < smt["95 % CI high"]  # the simulated shift
    users = tables["first_second_users.csv"][0]
    assert users["mean mean distance"] == pytest.approx(res["distances"][:, 2].mean())
    assert (users["paper all three"], users["paper none"]) == (4, 10)
    with pytest.raises(ValueError, match="unknown tasks"):
        analysis_tables({"p": res}, {}, ["reaching"])
    with pytest.raises(ValueError, match="population names must differ"):
        PreferenceAnalysisConfig(populations=[{"name": "x"}, {"name": "x"}])


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_a_run_writes_the_tables_of_every_population(tmp_path, small_front):
    from prefenvs.experiments.option_study.analysis import run_preference_analysis

    config = PreferenceAnalysisConfig(
        tasks=[{"source": "synthetic:reach", "n": 40}, {"source": "synthetic:push", "n": 40},
               {"source": "synthetic:press", "n": 40}],
        front=small_front, n_users=6, executions=2, space={"min_points": 3})
    out = run_preference_analysis(config, tmp_path / "run", verbose=0)
    means = read_rows(out / "means.csv")
    assert [(r["population"], r["task"]) for r in means][:4] == [
        ("shift", "task-0 (pick & place)"), ("shift", "task-1 (pushing)"),
        ("shift", "task-2 (erasing)"), ("shift", "overall")]
    assert {r["population"] for r in means} == {"shift", "none"}
    spread = read_rows(out / "spread.csv")
    assert all(int(r["front points"]) >= 3 and float(r["front diameter"]) <= np.sqrt(3) + 1e-9
               and float(r["max distance across users"]) <= float(r["front diameter"]) + 1e-9
               for r in spread)
    for name in ("covariances", "task_tests", "first_second", "first_second_users", "users"):
        assert read_rows(out / f"{name}.csv")


def test_the_documented_full_size_findings_hold_in_the_committed_results(repo):
    """docs/option_studies.md states these of the committed full-size run; they must hold."""
    import yaml

    results = repo / "docs" / "results"
    main, sse = results / "preference_analysis", results / "preference_analysis_sse_shift"
    config = PreferenceAnalysisConfig.model_validate(
        yaml.safe_load((main / "config.yaml").read_text()))
    assert (config.n_users, config.tasks_per_user, config.executions) == (20, 2, 5)  # full size

    def value(text):
        try:
            return float(text)
        except ValueError:
            return text  # a name, or "n.s." / "p < 0.05"

    def table(folder, name):
        return [{k: value(v) for k, v in row.items()} for row in read_rows(folder / f"{name}.csv")]

    for row in table(main, "spread"):  # every task reaches the diagonal, the front's diameter
        assert row["max distance across users"] == pytest.approx(np.sqrt(3))
        assert row["front diameter"] == pytest.approx(np.sqrt(3))
        assert row["distinct selections"] <= row["front points"]
    for row in table(main, "means"):
        if row["task"] != "overall":
            assert row["ANG"] > 1.5 * row["paper ANG"] and row["SSE"] > row["paper SSE"]
    cov = {(r["population"], r["task"], r["objective"]): r for r in table(main, "covariances")}
    for (pop, task, obj), r in cov.items():
        if obj == "SMT" and task != "overall":
            assert r["SMT"] > 5 * r["paper SMT"]  # many times the paper's variance
            assert r["ANG"] / np.sqrt(r["SMT"] * cov[(pop, task, "ANG")]["ANG"]) < -0.95
    none_tests = [r for r in table(main, "task_tests") if r["population"] == "none"]
    assert any(min(r["p ANG"], r["p SMT"]) < 0.05 for r in none_tests)  # fronts differ
    fs = {(r["population"], r["objective"]): r for r in table(main, "first_second")}
    assert fs[("shift", "SMT")]["max gap"] < 1e-3 and fs[("none", "SMT")]["max gap"] < 1e-3
    assert fs[("shift", "SMT")]["paired t-test p"] > 0.05  # the SMT shift is not found
    assert fs[("shift", "SMT")]["95 % CI high"] < 0.01  # far below the simulated 0.4
    assert fs[("shift", "SMT")]["users with p < 0.05"] <= fs[("none", "SMT")]["users with p < 0.05"]
    assert fs[("none", "SMT")]["users with p < 0.05"] > 0  # repeated selections, tiny gaps
    assert fs[("shift", "SSE")]["paired t-test p"] < 0.05 < fs[("none", "SSE")]["paired t-test p"]
    users = {r["population"]: r for r in table(main, "first_second_users")}
    assert users["shift"]["mean separability"] <= users["none"]["mean separability"] + 0.05
    sse_fs = {r["objective"]: r for r in table(sse, "first_second")}
    assert sse_fs["SSE"]["paired t-test p"] < 0.05 and sse_fs["SSE"]["mean gap of mean "
                                                                     "selections"] > 0.1
    assert sse_fs["ANG"]["paired t-test p"] > 0.05 and sse_fs["SMT"]["paired t-test p"] > 0.05
    assert all(sse_fs[o]["users with p < 0.05"] > fs[("none", o)]["users with p < 0.05"]
               for o in ("ANG", "SMT"))
    sse_users = table(sse, "first_second_users")[0]
    assert sse_users["mean mean distance"] > users["shift"]["mean mean distance"]
    assert all(r["paper mean mean distance"] > r["mean mean distance"]
               for r in [*users.values(), sse_users])
    noise0 = results / "preference_analysis_noise0"
    assert all(t.noise == 0 for t in PreferenceAnalysisConfig.model_validate(
        yaml.safe_load((noise0 / "config.yaml").read_text())).tasks)
    old_means = {(r["population"], r["task"]): r for r in table(main, "means")}
    for r in table(noise0, "means"):
        if r["task"] != "overall":
            old = old_means[(r["population"], r["task"])]
            assert abs(r["ANG"] - r["paper ANG"]) < abs(old["ANG"] - old["paper ANG"])
            assert abs(r["SMT"] - r["paper SMT"]) > abs(old["SMT"] - old["paper SMT"])
    fs0 = {(r["population"], r["objective"]): r for r in table(noise0, "first_second")}
    assert all(fs0[("shift", o)]["paired t-test p"] < 0.05 < fs0[("none", o)]["paired t-test p"]
               for o in OBJECTIVES)  # the SMT shift is found, and moves SSE and ANG too
    assert fs0[("none", "SMT")]["users with p < 0.05"] > fs0[("shift", "SMT")][
        "users with p < 0.05"]
    assert fs0[("shift", "SMT")]["95 % CI low"] > 0 > fs0[("none", "SMT")]["95 % CI low"]
    assert fs0[("shift", "SMT")]["95 % CI high"] < 0.4  # a fraction of the simulated shift
    assert all(r["max distance across users"] == pytest.approx(np.sqrt(3))
               for r in table(noise0, "spread"))
