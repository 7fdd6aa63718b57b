"""The committed ``docs/results/mosaic_rewards*`` files are what their CSVs give.

docs/mosaic.md includes ``table.md``, ``conclusions.md`` and ``replication_claims.md``; this
regenerates them (and the tests) from the committed ``metrics.csv`` files and fails when they
disagree, so the docs say only what the data show.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from prefenvs.experiments.config import load_config
from prefenvs.experiments.mosaic_rewards import MosaicRewardsConfig, paired_tests
from prefenvs.experiments.mosaic_rewards.report import (
    conclusions,
    mosaic_rewards_table,
    read_metrics,
    read_tests,
)

ROOT = Path(__file__).resolve().parents[3]
RESULTS = [(ROOT / "docs" / "results" / name, ROOT / "configs" / f"{name}.yaml")
           for name in ("mosaic_rewards", "mosaic_rewards_reasons", "mosaic_rewards_noisy",
                        "mosaic_rewards_converged", "mosaic_rewards_tasks",
                        "mosaic_rewards_teachers", "mosaic_rewards_mistake_buttonpress",
                        "mosaic_rewards_teachers20", "mosaic_rewards_mistake_highlights")]
CONVERGED = [ROOT / "docs" / "results" / name for name in (
    "mosaic_rewards_converged", "mosaic_rewards_tasks", "mosaic_rewards_teachers",
    "mosaic_rewards_mistake_buttonpress", "mosaic_rewards_teachers20",
    "mosaic_rewards_mistake_highlights")]


def read_csv(path: Path) -> list[dict[str, str]]:
    """A committed CSV's rows as strings."""
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize(("folder", "config_path"), RESULTS, ids=lambda p: Path(p).name)
def test_tables_are_generated_from_the_csvs(folder, config_path, assert_same_tests):
    config = load_config(config_path, MosaicRewardsConfig)
    rows = read_metrics(folder / "metrics.csv")
    assert {r["seed"] for r in rows} == set(config.seeds)
    tests = paired_tests(rows, config.alpha, config.effect_of_interest, config.family)
    committed = read_tests(folder / "tests.csv")
    assert_same_tests(tests, committed)
    metric = config.family[0]
    assert (folder / "table.md").read_text() == mosaic_rewards_table(rows, committed,
                                                                     metric) + "\n"
    assert (folder / "conclusions.md").read_text() == "\n".join(
        conclusions(committed, metric)) + "\n"


@pytest.mark.parametrize(("name", "primary"), [
    ("mosaic_rewards", "mosaic_rewards"), ("mosaic_rewards_rep20", "mosaic_rewards"),
    ("mosaic_rewards_converged", "mosaic_rewards_converged"),
    ("mosaic_rewards_tasks", "mosaic_rewards_tasks"),
    ("mosaic_rewards_teachers", "mosaic_rewards_teachers"),
    ("mosaic_rewards_mistake_buttonpress", "mosaic_rewards_mistake_buttonpress"),
    ("mosaic_rewards_teachers20", "mosaic_rewards_teachers20"),
    ("mosaic_rewards_mistake_highlights", "mosaic_rewards_mistake_highlights")])
def test_replication_claims_are_the_held_out_runs(name, primary):
    """Each replication checks its primary (both capped ones ``mosaic_rewards``'s tests)."""
    from prefenvs.experiments.claims import check_claims
    from prefenvs.experiments.mosaic_rewards.report import TEST_KEYS

    folder = ROOT / "docs" / "results" / name
    claims = check_claims(read_tests(ROOT / "docs" / "results" / primary / "tests.csv"),
                          read_tests(folder / "replication" / "tests.csv"), TEST_KEYS)
    text = (folder / "replication_claims.csv").read_text().splitlines()
    assert len(text) == len(claims) + 1
    statuses = [line.rsplit(",", 1)[1] for line in text[1:]]
    assert statuses == [c["status"] for c in claims]


def test_converged_comparison_and_stop_reasons_are_generated():
    """docs/mosaic.md's capped-against-converged and stop-reason tables are the CSVs' data."""
    from prefenvs.experiments.mosaic_rewards.report import (
        COMPARISON_FIELDS,
        STOP_FIELDS,
        stop_reasons,
        verdict_comparison,
    )

    results = ROOT / "docs" / "results"
    folder = results / "mosaic_rewards_converged"
    claims = folder / "replication_claims.csv"
    rows = verdict_comparison(read_tests(results / "mosaic_rewards" / "tests.csv"),
                              read_tests(folder / "tests.csv"),
                              read_csv(claims) if claims.is_file() else [])
    assert rows
    assert read_csv(folder / "capped_vs_converged.csv") == [
        {k: str(r[k]) for k in COMPARISON_FIELDS} for r in rows]
    stops = stop_reasons(read_metrics(folder / "metrics.csv"))
    assert read_csv(folder / "stop_reasons.csv") == [
        {k: str(r[k]) for k in STOP_FIELDS} for r in stops]


@pytest.mark.parametrize("folder", CONVERGED, ids=lambda p: p.name)
def test_stop_reasons_and_verdicts_are_generated(folder):
    """docs/mosaic.md's stop-reason and verdict tables are their run's CSVs' data: the stop
    reasons recounted from metrics.csv, each verdict and held-out status from tests.csv and
    replication_claims.csv."""
    from prefenvs.experiments.mosaic_rewards.report import (
        STOP_FIELDS,
        SUMMARY_FIELDS,
        stop_reasons,
        verdict_summary,
    )

    rows = read_metrics(folder / "metrics.csv")
    assert read_csv(folder / "stop_reasons.csv") == [
        {k: str(r[k]) for k in STOP_FIELDS} for r in stop_reasons(rows)]
    # one count per ensemble: Preference 1 and a MOSAIC fit 1 per objective, every seed
    for r in read_csv(folder / "stop_reasons.csv"):
        k = len(next(m for m in rows if m["task"] == r["task"]
                     and m["condition"] == "mosaic")["fit_stopped"].split(";"))
        per_seed = 1 if r["condition"] == "preference" else k
        assert int(r["ensembles"]) == per_seed * len({m["seed"] for m in rows})
        assert int(r["ensembles"]) == sum(int(r[s]) for s in ("target", "max_epochs",
                                                              "max_minibatches"))
    claims_path = folder / "replication_claims.csv"
    claims = read_csv(claims_path) if claims_path.is_file() else None
    assert read_csv(folder / "verdicts.csv") == [
        {k: str(r[k]) for k in SUMMARY_FIELDS}
        for r in verdict_summary(read_tests(folder / "tests.csv"), claims)]


def test_the_docs_read_of_the_other_tasks_and_teachers_is_their_verdicts():
    """docs/mosaic.md's "Read" bullets for the two converged runs beyond the corridor state
    these verdicts and held-out statuses."""
    def verdicts(name: str) -> dict[tuple[str, ...], tuple[str, str]]:
        with (ROOT / "docs" / "results" / name / "verdicts.csv").open(newline="") as fh:
            return {(r["task"].split("/")[-1], r["teacher"], r["condition"], r["baseline"],
                     r["rung"]): (r["primary"].split()[0], r["held_out"].split(":")[0])
                    for r in csv.DictReader(fh)}

    tasks = verdicts("mosaic_rewards_tasks")
    bp, hop = "MO-ButtonPress-v0", "mo-hopper-v5"
    for rung in ("10 answers", "30 answers"):
        assert tasks[(bp, "oracle", "mosaic_no_highlights", "preference", rung)] == (
            "equivalent", "held")
    assert tasks[(bp, "oracle", "mosaic_no_highlights", "preference", "100 answers")] == (
        "negligible", "held")
    assert tasks[(bp, "oracle", "mosaic_no_highlights", "preference", "10 min")] == (
        "worse", "held")
    for rung in ("100 answers", "10 min"):
        assert tasks[(hop, "oracle", "mosaic_no_highlights", "preference", rung)][0] == "worse"
        for task in (bp, hop):
            assert tasks[(task, "oracle", "mosaic", "preference", rung)][0] == "worse"
    for task in (bp, hop):
        assert tasks[(task, "oracle", "mosaic", "mosaic_no_highlights", "100 answers")][0] == \
            "equivalent"
        assert {v[0] for k, v in tasks.items() if k[0] == task and k[2:4] == (
            "oracle_weights", "mosaic_no_highlights")} <= {"equivalent", "negligible"}
    teachers = verdicts("mosaic_rewards_teachers")
    against = {v[0] for k, v in teachers.items() if k[2] in ("mosaic", "mosaic_no_highlights")
               and k[3] == "preference"}
    assert "better" not in against  # no MOSAIC condition shown better than Preference
    for task in ("SocialNav-v0", bp):
        assert teachers[(task, "noisy", "mosaic_no_highlights", "preference",
                         "100 answers")] == ("equivalent", "held")
    lead = verdicts("mosaic_rewards_mistake_buttonpress")
    assert lead[(bp, "mistake", "mosaic", "preference", "100 answers")] == ("better", "held")
    assert lead[(bp, "mistake", "mosaic_no_highlights", "preference", "100 answers")] == (
        "better", "not replicated")
    page = " ".join((ROOT / "docs" / "mosaic.md").read_text().split())
    for text in ("Under this teacher, MOSAIC with highlights beats Preference on MO-ButtonPress.",
                 "MOSAIC w/o highlights' lead did not replicate.",
                 "MO-ButtonPress: MOSAIC w/o highlights ties Preference per answer and loses "
                 "per person-minute.",
                 "The highlight term adds nothing on either task.",
                 "No MOSAIC condition is shown better than Preference under either teacher."):
        assert text in page


def test_erring_highlights_leave_the_lead_and_the_docs_say_so():
    """Highlights that follow the flipped labels: MOSAIC still better than Preference on
    MO-ButtonPress, held on the declared held-out seeds, and the docs say so."""
    folder = ROOT / "docs" / "results" / "mosaic_rewards_mistake_highlights"
    tests = {(t["teacher"], t["condition"], t["baseline"]): t
             for t in read_tests(folder / "tests.csv") if t["metric"] == "spearman"}
    for teacher in ("mistake", "mistake_highlights"):
        assert tests[(teacher, "mosaic", "preference")]["verdict"] == "better"
    without = [tests[(t, "mosaic_no_highlights", "preference")]["mean_diff"]
               for t in ("mistake", "mistake_highlights")]
    assert without[0] == without[1]  # it reads no highlights; the teachers' labels agree
    held = {(r["teacher"], r["condition"], r["baseline"]): r["held_out"]
            for r in read_csv(folder / "verdicts.csv")}
    for teacher in ("mistake", "mistake_highlights"):
        assert held[(teacher, "mosaic", "preference")].startswith("held: better")
    page = " ".join((ROOT / "docs" / "mosaic.md").read_text().split())
    t = tests[("mistake_highlights", "mosaic", "preference")]
    assert (f"MOSAIC is `better` than Preference by {t['mean_diff']:+.2f} "
            f"[{t['ci_low']:+.2f}, {t['ci_high']:+.2f}]") in page
    assert "both claims held on the held-out seeds and pools" in page


def test_the_n20_run_retests_the_n12_claims_and_the_docs_say_what_it_found():
    from prefenvs.experiments.claims import HELD, check_claims
    from prefenvs.experiments.mosaic_rewards.report import TEST_KEYS

    results = ROOT / "docs" / "results"
    folder = results / "mosaic_rewards_teachers20"
    earlier = [t for t in read_tests(results / "mosaic_rewards_teachers" / "tests.csv")
               if t["metric"] == "spearman"]
    claims = check_claims(earlier, read_tests(folder / "tests.csv"), TEST_KEYS)
    assert [r["status"] for r in read_csv(folder / "retest_claims.csv")] == [
        c["status"] for c in claims]
    held = sum(c["status"] in HELD for c in claims)
    own = [c for c in read_csv(folder / "replication_claims.csv") if c["metric"] == "spearman"]
    page = " ".join((ROOT / "docs" / "mosaic.md").read_text().split())
    assert (f"Of the n = 12 run's {len(claims)} Spearman claims, {held} held on these new seeds "
            f"and pools") in page
    assert (f"of this run's own {len(own)}, {sum(c['status'] in HELD for c in own)} held") in page
    rows = {(r["task"].split("/")[-1], r["teacher"], r["condition"], r["baseline"],
             r["rung"]): r["primary"].split()[0] for r in read_csv(folder / "verdicts.csv")}
    bp, hop, corridor = "MO-ButtonPress-v0", "mo-hopper-v5", "SocialNav-v0"
    assert rows[(bp, "mistake", "mosaic", "preference", "100 answers")] == "better"
    for task in (bp, hop, corridor):
        assert rows[(task, "noisy", "mosaic", "preference", "100 answers")] == "worse"
        assert rows[(task, "noisy", "mosaic_no_highlights", "preference", "100 answers")] != \
            "better"
        for teacher in ("noisy", "mistake"):
            assert rows[(task, teacher, "oracle_weights", "mosaic_no_highlights",
                         "100 answers")] in ("equivalent", "negligible")
