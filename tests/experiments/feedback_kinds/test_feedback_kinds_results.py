"""The committed feedback_kinds results: their tables and tests regenerate from metrics.csv."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest
import yaml

from prefenvs.experiments.feedback_kinds import (
    FeedbackKindsConfig,
    feedback_table,
    read_feedback_metrics,
)
from prefenvs.experiments.feedback_kinds.report import LOOK_FAMILY, sequential_kind_tests
from prefenvs.experiments.sequential import read_looks

RESULTS = Path(__file__).resolve().parents[3] / "docs" / "results"
RUNS = sorted(p.parent for p in RESULTS.glob("feedback_kinds_*/metrics.csv"))


@pytest.mark.parametrize("run", RUNS, ids=[r.name for r in RUNS])
def test_committed_table_and_tests_regenerate_from_the_metrics(run):
    config = FeedbackKindsConfig.model_validate(yaml.safe_load((run / "config.yaml").read_text()))
    rows = read_feedback_metrics(run / "metrics.csv")
    # a folder that grew records its looks, and its tests are sequential over them
    tests = sequential_kind_tests(rows, config.bound, config.seeds,
                                  read_looks(run, LOOK_FAMILY))
    assert (run / "table.md").read_text() == feedback_table(rows, config, tests)
    with (run / "tests.csv").open() as fh:
        saved = list(csv.DictReader(fh))
    assert [(t["kind"], t["verdict"]) for t in saved] == [(t["kind"], t["verdict"])
                                                          for t in tests]
    for s, t in zip(saved, tests, strict=True):
        for key in ("mean_diff", "p", "p_holm", "p_tost"):
            want = float(t[key])
            assert (math.isnan(want) and s[key] in ("", "nan")) or \
                float(s[key]) == pytest.approx(want, rel=1e-9, abs=1e-12)


def test_the_tier_2_conclusions_in_the_docs_are_the_committed_tests():
    """docs/feedback_kinds.md: at 16 seeds ratings are worse than comparisons (under the
    rational and the noisy teacher), choices and rankings are neither told apart nor shown
    equivalent within +-0.1, and the page states the wider bound each is equivalent within."""
    run = RESULTS / "feedback_kinds_cartpole_100k"
    with (run / "tests.csv").open() as fh:
        saved = list(csv.DictReader(fh))
    verdicts = {r["kind"]: (r["verdict"], int(r["n"])) for r in saved}
    assert verdicts == {"rating": ("worse", 16), "choice": ("undecided", 16),
                        "ranking": ("undecided", 16)}
    margins = {r["kind"]: float(r["tost_margin"]) for r in saved if r["verdict"] == "undecided"}
    assert all(0.1 < m < 0.25 for m in margins.values())  # wider than the bound
    with (run / "power_seeds0-7.csv").open() as fh:
        power = list(csv.DictReader(fh))
    (need,) = {int(r["seeds_per_kind"]) for r in power}
    paired = sorted(int(r["paired_seeds"]) for r in power if r["paired_seeds"])
    page = (RESULTS.parent / "feedback_kinds.md").read_text()
    assert f"**{need} seeds per kind**" in page and "Holm p = 0.035" in page
    assert f"{paired[0]}-{paired[-1]} paired seeds" in " ".join(page.split())
    assert (f"+-{margins['choice']:.2f} (choices) and +-{margins['ranking']:.2f} (rankings)"
            in " ".join(page.split()))
    with (RESULTS / "feedback_kinds_cartpole_100k_noisy" / "tests.csv").open() as fh:
        (noisy,) = list(csv.DictReader(fh))
    assert (noisy["kind"], noisy["verdict"], noisy["n"]) == ("rating", "worse", "16")
    assert float(noisy["mean_diff"]) < 0 and f"p = {float(noisy['p_holm']):.3f}" in page


def test_the_sac_tier_2_conclusions_in_the_docs_are_the_committed_tests():
    """docs/feedback_kinds.md and the README: on Pendulum the choice is better per label at 20
    answers and equivalent at 100; per person-minute no kind is better than comparisons; the
    power analysis from seeds 0-7 asks 8 paired seeds for the choice."""
    run = RESULTS / "feedback_kinds_pendulum"
    with (run / "tests.csv").open() as fh:
        tests = {(r["ladder"], int(r["budget"]), r["kind"]): r for r in csv.DictReader(fh)}
    assert {k: t["verdict"] for k, t in tests.items()} == {
        ("labels", 20, "choice"): "better", ("labels", 100, "choice"): "equivalent",
        ("labels", 20, "rating"): "undecided", ("labels", 100, "rating"): "undecided",
        ("minutes", 6, "choice"): "undecided", ("minutes", 15, "choice"): "undecided",
        ("minutes", 6, "rating"): "undecided", ("minutes", 15, "rating"): "undecided"}
    assert all(int(t["n"]) == 16 for t in tests.values())
    assert not any(t["verdict"] == "better" for k, t in tests.items() if k[0] == "minutes")
    page = " ".join((RESULTS.parent / "feedback_kinds.md").read_text().split())
    better = tests[("labels", 20, "choice")]
    assert f"Holm p = {float(better['p_holm']):.3f}" in page
    rating = tests[("labels", 100, "rating")]
    assert f"Holm's p over the eight tests is {float(rating['p_holm']):.3f}" in page
    for rung in (6, 15):
        margin = float(tests[("minutes", rung, "choice")]["tost_margin"])
        assert f"equivalent within +-{margin:.2f}" in page
    with (run / "power_seeds0-7.csv").open() as fh:
        power = {r["kind"]: r for r in csv.DictReader(fh)}
    assert f"**{power['choice']['paired_seeds']} paired seeds**" in page
    assert (f"between ratings and comparisons at {power['rating']['paired_seeds']}" in page
            and f"would need {power['comparison']['seeds_per_kind']} a kind" in page)


def test_the_sac_normalizer_sentence_is_the_committed_metrics():
    """docs/feedback_kinds.md quotes the Pendulum run's SAC and random means from metrics.csv
    and says the per-seed SAC returns are not kept (metrics.csv has no ``sac`` rows), so no
    median or per-seed range is quoted."""
    with (RESULTS / "feedback_kinds_pendulum" / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert rows and not any(r["kind"] == "sac" for r in rows)
    (sac,) = {float(r["sac_return"]) for r in rows}
    (rand,) = {float(r["random_return"]) for r in rows}
    page = " ".join((RESULTS.parent / "feedback_kinds.md").read_text().split())
    assert (f"reaches a mean return of {sac:.0f} over the 16 seeds (the normalizer; random "
            f"actions {rand:.0f})") in page
    assert "median return" not in page


def test_runs_at_500_in_the_docs_are_the_committed_metrics():
    """docs/feedback_kinds.md and docs/prefppo.md: of the 16-seed CartPole run (100k steps,
    400 labels), how many runs of each kind ended at CartPole's 500 (eval_return, the mean of
    5 evaluation episodes); the prefppo page gives the comparison count beside its in-sample
    5 of 5."""
    with (RESULTS / "feedback_kinds_cartpole_100k" / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    at_500 = {}
    for kind in ("comparison", "rating", "choice"):
        runs = [r for r in rows if r["kind"] == kind]
        assert len(runs) == 16
        at_500[kind] = sum(float(r["eval_return"]) >= 500 for r in runs)
    kinds = " ".join((RESULTS.parent / "feedback_kinds.md").read_text().split())
    assert (f"{at_500['rating']} of 16 rating runs ended at 500, against "
            f"{at_500['comparison']} of 16 comparison runs (and {at_500['choice']} of 16 "
            "choice runs)") in kinds
    assert f"below ended at 500 on {at_500['comparison']} of 16 comparison runs" in kinds
    prefppo = " ".join((RESULTS.parent / "prefppo.md").read_text().split())
    assert f"ended at 500 on {at_500['comparison']} of 16 seeds" in prefppo
    assert "the seeds the 400-label schedule was chosen on" in prefppo
