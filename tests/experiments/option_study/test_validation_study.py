"""The validation study: the five roles, ranks by role, the statistics, recorded rankings."""

from pathlib import Path

import numpy as np
import pytest

from oracles import LabelStore, PreferenceSpaceUser, RankingAnswer
from prefenvs.elmap.front import pareto_front
from prefenvs.experiments.option_study.validation import (
    ROLES,
    ValidationStudyConfig,
    rank_statistics,
    ranks_by_role,
    recorded_ranks,
    run_validation_study,
    validation_options,
    validation_query,
)

TINY = {"n_evals": 200, "pop_size": 50}


def test_roles_are_the_extremes_the_knee_and_a_point_the_mix_dominates(small_demo):
    front = pareto_front(small_demo, **TINY)
    opts = validation_options(front, np_margin=0.1)
    taken = []  # each role is the best point at least role_gap from the roles before it
    for j, role in enumerate(("min_sse", "min_angular", "min_jerk")):
        far = np.ones(len(front.preference), bool)
        for i in taken:
            far &= np.linalg.norm(front.preference - front.preference[i], axis=1) >= 0.05
        assert opts[role].objectives[j] == front.objectives[far, j].min()
        taken.append(opts[role].meta["front_index"])
    paper = validation_options(front, np_margin=0.1, role_gap=None)
    for j, role in enumerate(("min_sse", "min_angular", "min_jerk")):
        assert paper[role].objectives[j] == front.objectives[:, j].min()
    knee = np.argmin(np.linalg.norm(front.preference, axis=1))
    np.testing.assert_array_equal(opts["mix"].objectives, front.objectives[knee])
    np_raw = front.normalize(opts["non_pareto"].objectives)
    assert np.all(np_raw >= front.preference[knee] + opts["non_pareto"].meta["margin"] - 1e-12)
    # dominated by the mix: worse on every objective, so off the front
    assert np.all(opts["non_pareto"].objectives > opts["mix"].objectives)


def test_ranks_by_role_follow_the_shown_order(small_demo):
    front = pareto_front(small_demo, **TINY)
    opts = validation_options(front)
    order = np.array([4, 2, 0, 1, 3])  # shown: NP, min_jerk, min_sse, min_angular, mix
    q = validation_query(opts, order, "reach", small_demo)
    answer = RankingAnswer.from_order([1, 0, 4, 2, 3])  # best: min_jerk, NP, mix, sse, ang
    np.testing.assert_array_equal(ranks_by_role(q, answer), [4, 5, 1, 3, 2])


def test_statistics_find_np_last_when_it_is():
    rng = np.random.default_rng(0)
    ranks = np.array([np.r_[rng.permutation(4) + 1, 5] for _ in range(12)], dtype=float)
    s = rank_statistics(ranks)
    assert s["np_last"] == 12 and s["np_last_p"] == pytest.approx(0.2**12)
    assert all(p < 0.01 for p in s["np_vs"].values())
    assert s["mean"][ROLES.index("non_pareto")] == 5.0
    none = rank_statistics(np.tile([1.0, 2, 3, 4, 5], (6, 1))[:, ::-1].copy())
    assert none["np_last"] == 0 and none["np_vs"]["mix"] == 1.0


def test_shortfall_users_never_prefer_a_dominated_option():
    user = PreferenceSpaceUser([0.9, 0.9, 0.9], mode="nearest", utility="shortfall")
    better, worse = np.array([0.3, 0.3, 0.3]), np.array([0.5, 0.6, 0.4])
    assert user.pick(np.stack([worse, better])) == 1
    distance = PreferenceSpaceUser([0.9, 0.9, 0.9], mode="nearest")
    assert distance.pick(np.stack([worse, better])) == 0  # the paper's model prefers it


def test_study_runs_and_its_labels_give_the_same_ranks(tmp_path):
    config = ValidationStudyConfig.model_validate({
        "tasks": [{"source": "synthetic:reach", "n": 50}], "front": TINY, "n_users": 4,
        "populations": [{"user_kind": "on_front"}]})
    out = run_validation_study(config, tmp_path / "run", verbose=0)
    text = (out / "summary.md").read_text()
    assert "4 rankings of five reproductions" in text and (out / "ranks_0.png").is_file()
    with LabelStore(out / "labels.sqlite", create=False) as store:
        rows = recorded_ranks(store)
    assert len(rows) == 4 and all(sorted(r[x] for x in ROLES) == [1, 2, 3, 4, 5] for r in rows)
    again = run_validation_study(config.model_copy(update={"labels": str(out / "labels.sqlite")}),
                                 tmp_path / "again", verbose=0)
    assert (again / "ranks.csv").read_text().count("\n") == 5


def test_roles_on_one_front_point_are_shown_as_different_options(small_demo):
    """On this small front the lowest SSE is also the lowest angular error (bars 0/0/1)."""
    from oracles.human.render import equal_options

    front = pareto_front(small_demo, **TINY)
    best = front.extremes()
    assert best["sse"] == best["angular"]  # the case: the paper's roles share a point
    paper = validation_query(validation_options(front, role_gap=None), np.arange(5), "reach",
                             small_demo)
    assert equal_options(paper) == [(0, 1)]
    opts = validation_options(front)
    points = np.array([front.preference[opts[r].meta["front_index"]]
                       for r in ("min_sse", "min_angular", "min_jerk", "mix")])
    gaps = np.linalg.norm(points[:, None] - points[None], axis=-1)[np.triu_indices(4, 1)]
    assert gaps.min() >= 0.05
    assert equal_options(validation_query(opts, np.arange(5), "reach", small_demo)) == []


COMMITTED = Path(__file__).resolve().parents[3] / "docs" / "results" / "validation_study"


def test_the_committed_run_is_the_configs_run(tmp_path):
    """docs/results/validation_study/ is `prefenvs run configs/validation_study.yaml` as it
    runs now (deterministic, about 5 s): the same config and the same rankings."""
    import yaml

    root = COMMITTED.parents[2]
    config = ValidationStudyConfig.model_validate(
        yaml.safe_load((root / "configs" / "validation_study.yaml").read_text()))
    assert config == ValidationStudyConfig.model_validate(
        yaml.safe_load((COMMITTED / "config.yaml").read_text()))
    out = run_validation_study(config, tmp_path / "run", verbose=0)
    assert (out / "ranks.csv").read_text() == (COMMITTED / "ranks.csv").read_text()


def test_the_docs_reading_of_the_committed_ranks_holds():
    """docs/option_studies.md: NP last in at most 2 of 20 rankings per population (no more
    often than chance's 1 in 5); on-front and shortfall users rank NP behind the mix and ahead
    of Min SMT; uniform users with the distance model rank NP first on average."""
    import csv

    with (COMMITTED / "ranks.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    stats = {}
    for population in dict.fromkeys(r["population"] for r in rows):
        ranks = np.array([[float(r[role]) for role in ROLES] for r in rows
                          if r["population"] == population])
        stats[population] = rank_statistics(ranks)
    assert set(stats) == {"uniform/distance/0.05", "on_front/distance/0.05",
                          "uniform/shortfall/0.05"}
    assert {s["n"] for s in stats.values()} == {20}
    most_last = max(s["np_last"] for s in stats.values())
    assert most_last / 20 <= 0.2
    mean = {p: dict(zip(ROLES, s["mean"], strict=True)) for p, s in stats.items()}
    for population in ("on_front/distance/0.05", "uniform/shortfall/0.05"):
        m = mean[population]
        assert m["mix"] < m["non_pareto"] < m["min_jerk"]
    assert min(mean["uniform/distance/0.05"], key=mean["uniform/distance/0.05"].get) \
        == "non_pareto"
    page = " ".join((COMMITTED.parents[1] / "option_studies.md").read_text().split())
    assert f"in no population is NP ranked last in more than {most_last} of its 20" in page
    assert "rank NP first on average" in page
