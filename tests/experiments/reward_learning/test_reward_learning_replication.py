"""The replication check of reward_learning: orderings of kinds compared across seed sets."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from prefenvs.experiments.reward_learning.replication import (
    REPLICATION_FIELDS,
    _order,
    main,
    replication,
    replication_lines,
    replication_table,
)


def _run(gaps: dict[str, float], seeds: range, noise: float = 0.01, ladder: str = "labels",
         budgets: tuple[float, ...] = (10.0,)) -> list[dict]:
    """Rows of a run: per seed a base score, each kind at base + its gap + noise."""
    rng = np.random.default_rng(seeds.start)
    out = []
    for budget in budgets:
        for seed in seeds:
            base = 0.5 + 0.1 * rng.normal()
            for kind, gap in gaps.items():
                v = base + gap + (noise * rng.normal() if kind != "comparison" else 0.0)
                out.append({"task": "T", "teacher": "oracle", "ladder": ladder,
                            "budget": budget, "kind": kind, "seed": seed,
                            "pair_accuracy": v, "spearman": v, "epic": 1 - v})
    return out


FIRST = {"comparison": 0.0, "rating": 0.2, "choice": 0.0}


def test_the_same_ordering_on_other_seeds_replicates():
    rows = replication(_run(FIRST, range(0, 20)), _run(FIRST, range(20, 40)))
    (r,) = rows
    assert r["verdict"] == "replicated" and r["pairs"] == 3
    # rating > comparison and rating > choice ordered on both; comparison vs choice in neither
    assert (r["same"], r["reversed"], r["neither"], r["apart"]) == (2, 0, 1, 0)
    assert r["best_first"] == r["best_second"] == "rating"
    assert (r["seeds_first"], r["seeds_second"], r["n_first"]) == ("0-19", "20-39", 20)
    # EPIC is a distance: the best kind is the lowest one, the ordering the same
    (e,) = replication(_run(FIRST, range(0, 20)), _run(FIRST, range(20, 40)), "epic")
    assert e["best_first"] == "rating" and e["verdict"] == "replicated"


def test_a_reversed_pair_and_a_gap_of_another_size_are_named():
    reversed_ = {"comparison": 0.0, "rating": -0.2, "choice": 0.0}
    (r,) = replication(_run(FIRST, range(0, 20)), _run(reversed_, range(20, 40)))
    assert r["verdict"] == "reversed" and r["reversed"] == 2  # rating vs both others
    assert r["best_second"] in {"comparison", "choice"}
    smaller = {"comparison": 0.0, "rating": 0.05, "choice": 0.0}
    (s,) = replication(_run(FIRST, range(0, 20)), _run(smaller, range(20, 40)))
    assert s["verdict"] == "size differs" and s["reversed"] == 0 and s["apart"] >= 1
    # a noisier replication that cannot tell the pair apart does not contradict it, and it
    # does not replicate it either
    noisy = _run(FIRST, range(20, 40))
    for r in noisy:  # the gap of 0.2 with +-1 around it: a CI spanning 0 and 0.2
        if r["kind"] == "rating":
            r["spearman"] += 1.0 if r["seed"] % 2 else -1.0
    (u,) = replication(_run(FIRST, range(0, 20)), noisy)
    assert (u["verdict"], u["first_only"], u["apart"]) == ("partly replicated", 2, 0)


def test_nothing_ordered_on_either_seed_set_is_not_a_replication():
    """The review's case: 0 of 6 pairs ordered, which the old check called "same ordering"."""
    flat = {"comparison": 0.0, "rating": 0.0, "choice": 0.0}
    (r,) = replication(_run(flat, range(0, 20), noise=0.3), _run(flat, range(20, 40), noise=0.3))
    assert (r["same"], r["reversed"], r["first_only"]) == (0, 0, 0)
    assert r["verdict"] == "nothing ordered"


def test_no_verdict_below_three_seeds_and_only_shared_cells_count():
    (r,) = replication(_run(FIRST, range(0, 20)), _run(FIRST, range(20, 22)))
    assert r["verdict"] == "n < 3" and r["n_second"] == 2
    assert "no verdict" in replication_lines([r])[0]
    assert replication_table([r]).splitlines()[2].endswith("| n < 3: no verdict |")
    # the replication's other budget and ladder have no counterpart: not compared
    other = _run(FIRST, range(20, 40), budgets=(10.0, 100.0)) + _run(
        FIRST, range(20, 40), ladder="minutes")
    (only,) = replication(_run(FIRST, range(0, 20)), other)
    assert (only["ladder"], only["pairs"]) == ("labels", 3)


def test_the_interval_of_the_paired_difference_is_scipys():
    rng = np.random.default_rng(3)
    a = {s: float(x) for s, x in enumerate(rng.normal(0.3, 1.0, 12))}
    b = {s: float(x) for s, x in enumerate(rng.normal(0.0, 1.0, 12))}
    n, sign, lo, hi = _order(a, b)
    ci = stats.ttest_rel(list(a.values()), list(b.values())).confidence_interval(0.95)
    assert n == 12 and (lo, hi) == pytest.approx((ci.low, ci.high))
    assert sign == (1 if ci.low > 0 else -1 if ci.high < 0 else 0)


def test_the_command_writes_the_csv(tmp_path, capsys):
    from prefenvs.experiments.runs import write_csv

    fields = ["task", "teacher", "kind", "ladder", "budget", "seed", "answers", "labels",
              "person_seconds", "pair_accuracy", "spearman", "epic", "train_accuracy",
              "seconds"]
    for name, seeds in (("a", range(0, 10)), ("b", range(10, 20))):
        (tmp_path / name).mkdir()
        rows = [{**r, "answers": 10, "labels": 10, "person_seconds": 1.0,
                 "train_accuracy": 1.0, "seconds": 1.0} for r in _run(FIRST, seeds)]
        write_csv(tmp_path / name / "metrics.csv", rows, fields)
    assert main([str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "o"),
                 "--metric", "spearman", "epic"]) == 0
    with (tmp_path / "o" / "replication.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == REPLICATION_FIELDS
    assert [(r["metric"], r["verdict"]) for r in rows] == [("spearman", "replicated"),
                                                           ("epic", "replicated")]
    assert "replicated" in capsys.readouterr().out
    table = (tmp_path / "o" / "replication_table.md").read_text().splitlines()
    assert len(table) == 2 + 2  # header, rule, one line per metric
    # rating is ordered above comparison and choice on both seed sets: 2 ordered, both the same
    assert "| 3 | 2 (2 / 0 / 0) | 0 | 0 | rating, rating | replicated |" in table[2]



SAVED_KEYS = ("task", "teacher", "ladder", "metric", "pairs", "same", "reversed", "verdict")
"""The columns of a committed replication.csv that its regeneration must repeat."""


def _fields(rows, keys):
    """The rows (from a CSV or from :func:`replication`) reduced to ``keys``, as text."""
    return [{k: str(r[k]) for k in keys} for r in rows]


def test_committed_replication_matches_the_docs():
    """docs/results/reward_learning/replication.csv and the docs' sentences come from the
    committed metrics of both seed sets."""
    from prefenvs.experiments.reward_learning.report import read_metrics

    root = Path(__file__).resolve().parents[3]
    results = root / "docs" / "results" / "reward_learning"
    first = read_metrics(results / "metrics.csv")
    second = read_metrics(results / "replication" / "metrics.csv")
    with (results / "replication.csv").open() as fh:
        saved = list(csv.DictReader(fh))
    metrics = list(dict.fromkeys(s["metric"] for s in saved))
    assert "spearman" in metrics
    rows = [r for m in metrics for r in replication(first, second, m)]
    assert _fields(saved, SAVED_KEYS) == _fields(rows, SAVED_KEYS)
    page = (root / "docs" / "reward_learning.md").read_text()
    for line in replication_lines(rows):
        assert line in page


def test_two_seed_blocks_of_one_feedback_kinds_run_are_compared(tmp_path, capsys):
    """A feedback_kinds metrics.csv (no teacher or ladder column), split by --*-seeds."""
    from prefenvs.experiments.runs import write_csv

    fields = ["task", "kind", "budget", "seed", "queries", "labels", "person_seconds",
              "eval_return", "normalized_return", "sac_return", "random_return", "seconds"]
    rows = [{"task": r["task"], "kind": r["kind"], "budget": 400, "seed": r["seed"],
             "queries": 400, "labels": 400, "person_seconds": 1.0, "eval_return": 0.0,
             "normalized_return": r["spearman"], "sac_return": 500.0, "random_return": 20.0,
             "seconds": 1.0} for r in _run(FIRST, range(0, 16))]
    write_csv(tmp_path / "metrics.csv", rows, fields)
    one = str(tmp_path / "metrics.csv")
    assert main([one, one, "--out", str(tmp_path / "o"), "--metric", "normalized_return",
                 "--first-seeds", *map(str, range(8)), "--second-seeds",
                 *map(str, range(8, 16))]) == 0
    with (tmp_path / "o" / "replication.csv").open() as fh:
        (row,) = list(csv.DictReader(fh))
    assert (row["teacher"], row["ladder"], row["verdict"]) == ("scripted", "labels",
                                                               "replicated")
    assert (row["n_first"], row["n_second"]) == ("8", "8")
    assert "seeds 0-7" in capsys.readouterr().out


def test_committed_ladder_replication_splits_its_seeds_and_matches_the_docs():
    """The ladder's replication compares its seeds 0-9 with 10-19 under every teacher: the
    committed CSV and table come from its committed metrics, and the docs include the table."""
    from prefenvs.experiments.reward_learning.report import read_metrics

    root = Path(__file__).resolve().parents[3]
    results = root / "docs" / "results" / "reward_learning_ladder"
    rows = read_metrics(results / "metrics.csv")
    first = [r for r in rows if r["seed"] < 10]
    second = [r for r in rows if r["seed"] >= 10]
    with (results / "replication.csv").open() as fh:
        saved = list(csv.DictReader(fh))
    metrics = list(dict.fromkeys(s["metric"] for s in saved))
    again = [r for m in metrics for r in replication(first, second, m)]
    assert len({(r["task"], r["teacher"]) for r in again}) > 4  # more teachers than the oracle
    assert _fields(saved, (*SAVED_KEYS, "apart")) == _fields(again, (*SAVED_KEYS, "apart"))
    assert (results / "replication_table.md").read_text() == replication_table(again)
    page = (root / "docs" / "reward_learning.md").read_text()
    assert "results/reward_learning_ladder/replication_table.md" in page
