"""The committed tier-2 MOSAIC runs regenerate from their own CSVs, file by file."""

from __future__ import annotations

import csv
import math
import shutil
from pathlib import Path

import pytest

from prefenvs.experiments.config import read_yaml
from prefenvs.experiments.mosaic.policies import MosaicPoliciesConfig, write_report
from prefenvs.experiments.mosaic.policies.report import (
    final_rows,
    paired_tests,
    power_rows,
    read_metrics,
)
from prefenvs.experiments.runs import read_csv_typed

RESULTS = Path(__file__).parents[3] / "docs" / "results"
FOLDERS = [p for p in (RESULTS / "mosaic_policies_pilot", RESULTS / "mosaic_policies",
                       RESULTS / "mosaic_policies" / "replication",
                       RESULTS / "mosaic_policies_inheritance",
                       RESULTS / "mosaic_policies_inheritance" / "replication",
                       RESULTS / "mosaic_policies_weights",
                       RESULTS / "mosaic_policies_weights" / "replication",
                       RESULTS / "mosaic_policies_fit_audit",
                       RESULTS / "mosaic_policies_fit_audit_schema3",
                       RESULTS / "mosaic_policies_budget_probe",
                       RESULTS / "mosaic_policies_inheritance_powered",
                       RESULTS / "mosaic_policies_inheritance_powered" / "replication",
                       RESULTS / "mosaic_policies_decoupled",
                       RESULTS / "mosaic_policies_decoupled" / "replication",
                       RESULTS / "mosaic_policies_inheritance_decoupled",
                       RESULTS / "mosaic_policies_inheritance_decoupled" / "replication",
                       RESULTS / "mosaic_policies_inheritance_powered_decoupled",
                       RESULTS / "mosaic_policies_inheritance_powered_decoupled" / "replication",
                       RESULTS / "mosaic_policies_weights_decoupled",
                       RESULTS / "mosaic_policies_weights_decoupled" / "replication",
                       RESULTS / "mosaic_policies_20k",
                       RESULTS / "mosaic_policies_20k" / "replication")
           if (p / "metrics.csv").is_file()]


RERUNS = {  # decoupled re-run: (run re-run, conditions trained again, premise conditions,
    #                            premise seeds), as each folder's DECLARED.md says
    "mosaic_policies_decoupled": ("mosaic_policies", ["weighted_mosaic"],
                                  ["preference", "mosaic_no_highlights", "mosaic"],
                                  range(508, 524)),
    "mosaic_policies_inheritance_decoupled": ("mosaic_policies_inheritance",
                                              ["weighted_mosaic_no_inheritance"],
                                              ["weighted_mosaic"], range(800, 804)),
    "mosaic_policies_inheritance_powered_decoupled": (
        "mosaic_policies_inheritance_powered", ["weighted_mosaic_no_inheritance"],
        ["weighted_mosaic"], range(1200, 1208)),
    "mosaic_policies_weights_decoupled": ("mosaic_policies_weights", ["mosaic_oracle_weights"],
                                          ["mosaic_no_highlights", "preference"],
                                          range(1000, 1008)),
}


def _same(a: object, b: object) -> bool:
    try:
        x, y = float(a), float(b)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return str(a) == str(b)
    return (math.isnan(x) and math.isnan(y)) or x == pytest.approx(y, rel=1e-9, abs=1e-9)


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def _assert_rows(computed: list[dict], path: Path) -> None:
    committed = _rows(path)
    assert len(computed) == len(committed), path
    for new, old in zip(computed, committed, strict=True):
        for key, value in old.items():
            assert _same(new[key], value), (path.name, key, new[key], value)


def test_there_are_committed_runs():
    assert RESULTS / "mosaic_policies_pilot" in FOLDERS


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: str(p.relative_to(RESULTS)))
def test_metrics_tests_and_power_recompute(folder):
    config = MosaicPoliciesConfig.model_validate(read_yaml(folder / "config.yaml"))
    curves = read_csv_typed(folder / "curves.csv", ints={"seed", "timestep", "labels"},
                            text={"task", "condition", "objective"})
    committed = read_metrics(folder / "metrics.csv")
    seconds = {(r["task"], r["condition"], r["seed"]): r["seconds"] for r in committed}
    _assert_rows(final_rows(curves, seconds, config), folder / "metrics.csv")
    _assert_rows(paired_tests(committed, config), folder / "tests.csv")
    _assert_rows(power_rows(committed, config), folder / "power.csv")
    assert sorted({r["seed"] for r in committed}) == sorted(config.seeds)


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: str(p.relative_to(RESULTS)))
def test_tables_regenerate(folder, tmp_path):
    copy = tmp_path / "copy"
    copy.mkdir()
    inputs = ("metrics.csv", "tests.csv", "curves.csv", "config.yaml",
              "replication_claims.csv")
    for name in inputs:
        if (folder / name).is_file():
            shutil.copy(folder / name, copy / name)
    write_report(copy)
    for name in ("table.md", "conclusions.md", "replication_claims.md"):
        if (folder / name).is_file():
            assert (copy / name).read_text() == (folder / name).read_text(), name


@pytest.mark.parametrize("folder", [f for f in FOLDERS if (f / "replication_claims.csv").is_file()],
                         ids=lambda p: str(p.relative_to(RESULTS)))
def test_replication_claims_recompute(folder):
    from prefenvs.experiments.claims import check_claims
    from prefenvs.experiments.mosaic.policies.report import TEST_KEYS, read_tests

    claims = check_claims(read_tests(folder / "tests.csv"),
                          read_tests(folder / "replication" / "tests.csv"), TEST_KEYS)
    _assert_rows(claims, folder / "replication_claims.csv")


@pytest.mark.skipif(not (RESULTS / "mosaic_policies" / "tests.csv").is_file(),
                    reason="the primary run is not committed")
def test_the_docs_read_of_table_one_is_its_tests():
    """docs/mosaic.md's "Read" bullets under Table I state these verdicts (the run with every
    run's own answers)."""
    tests = {(t["metric"], t["condition"], t["baseline"]): t["verdict"]
             for t in _rows(RESULTS / "mosaic_policies_decoupled" / "tests.csv")}
    for cond in ("mosaic_no_highlights", "mosaic", "weighted_mosaic"):
        for metric in ("normalized_return", "weighted_total", "total"):
            assert tests[(metric, cond, "preference")] == "worse", (metric, cond)
    assert tests[("normalized_return", "mosaic", "mosaic_no_highlights")] == "worse"
    assert tests[("normalized_return", "weighted_mosaic", "mosaic")] == "equivalent"
    page = " ".join((RESULTS.parent / "mosaic.md").read_text().split())
    for text in ("Preference beats every MOSAIC condition on the corridor at this budget.",
                 "MOSAIC is `worse` than MOSAIC w/o highlights",
                 "Weighted MOSAIC is `equivalent` to MOSAIC within ±0.1 on the primary seeds "
                 "and again on the held-out ones (held)",
                 "On the held-out seeds** every claim held"):
        assert text in page
    claims = {(c["condition"], c["baseline"]): c["status"]
              for c in _rows(RESULTS / "mosaic_policies_decoupled" / "replication_claims.csv")
              if c["metric"] == "normalized_return"}
    assert claims.pop(("mosaic_no_highlights", "preference")) == "held: same sign"
    assert set(claims.values()) == {"held"} and len(claims) == 4
    coupled = {(c["condition"], c["baseline"]): c["status"]
               for c in _rows(RESULTS / "mosaic_policies" / "replication_claims.csv")
               if c["metric"] == "normalized_return"}
    assert coupled[("weighted_mosaic", "mosaic")] == "not replicated"  # as the docs say


def test_the_decoupled_table_one_kept_its_premise_and_moved_only_weighted_mosaic():
    """The declared premise check: the 48 re-trained runs of the other conditions (seeds
    508-523) end where Table I's did on every metric; the shift tables regenerate."""
    from prefenvs.experiments.mosaic.policies.rerun import rerun_shift

    folder = RESULTS / "mosaic_policies_decoupled"
    contrasts = [list(c) for c in MosaicPoliciesConfig.model_fields["contrasts"].default]
    pairs = ((RESULTS / "mosaic_policies", folder, "shift.csv", None),
             (RESULTS / "mosaic_policies", folder, "premise_shift.csv", range(508, 524)),
             (RESULTS / "mosaic_policies" / "replication", folder / "replication", "shift.csv",
              None))
    for before, after, name, seeds in pairs:
        expected = rerun_shift(_rows(before / "metrics.csv"), _rows(after / "metrics.csv"),
                               contrasts, seeds=seeds)
        committed = _rows(after / name)
        assert len(committed) == len(expected), name
        for got, want in zip(committed, expected, strict=True):
            assert all(_same(got[k], want[k]) for k in want), (name, got, want)
    old, new = _rows(RESULTS / "mosaic_policies" / "metrics.csv"), _rows(folder / "metrics.csv")
    for metric in ("normalized_return", "weighted_total", "total"):
        rows = {r["row"]: r for r in rerun_shift(old, new, [], metric=metric,
                                                 seeds=range(508, 524))}
        for condition in ("preference", "mosaic_no_highlights", "mosaic"):
            assert (rows[condition]["n"], rows[condition]["changed"]) == (16, 0), metric
        assert rows["weighted_mosaic"]["changed"] == 16
    page = " ".join((RESULTS.parent / "mosaic.md").read_text().split())
    top = max(float(r["max_abs_shift"]) for r in _rows(folder / "shift.csv"))
    assert f"by up to {top:.2f} of the normalized return on one seed" in page
    assert "All 48 re-trained runs of the three conditions end exactly where Table I's did" \
        in page


@pytest.mark.skipif(not (RESULTS / "mosaic_policies_inheritance" / "tests.csv").is_file(),
                    reason="the inheritance run is not committed")
def test_the_docs_read_of_inheritance_is_its_csvs():
    folder = RESULTS / "mosaic_policies_inheritance"
    (test,) = [t for t in _rows(folder / "tests.csv") if t["family"] == "primary"]
    (claim,) = [c for c in _rows(folder / "replication_claims.csv")
                if c["metric"] == "normalized_return"]
    (power,) = _rows(folder / "power.csv")
    assert (test["verdict"], test["n"], claim["status"], claim["other_verdict"]) == (
        "worse", "30", "not replicated", "undecided")
    page = " ".join((RESULTS.parent / "mosaic.md").read_text().split())
    assert (f"their power at the bound was {float(power['replication_power']):.2f}, and the "
            f"run's own spread asks {power['paired_seeds']} paired seeds") in page


@pytest.mark.parametrize("folder", [f for f in FOLDERS if (f / "reward_fits.csv").is_file()],
                         ids=lambda p: str(p.relative_to(RESULTS)))
def test_reward_fit_stops_recount_from_every_fit(folder):
    from prefenvs.experiments.mosaic.policies.fits import STOP_FIELDS, stop_summary

    fits = read_csv_typed(folder / "reward_fits.csv",
                          ints={"seed", "round", "timestep", "answers", "epochs", "minibatches"},
                          text={"task", "condition", "objective", "stopped"})
    _assert_rows(stop_summary(fits), folder / "reward_fit_stops.csv")
    config = MosaicPoliciesConfig.model_validate(read_yaml(folder / "config.yaml"))
    rounds = config.pebble.max_feedback // config.pebble.reward_batch
    # every run trained into the folder kept every round's fits; a re-run folder keeps the
    # earlier results of the runs it did not train again, which have fit records only where
    # the earlier run was made after the learners kept them
    allowed = {c: {len(config.seeds)} for c in config.conditions}
    rerun = RERUNS.get(folder.name if folder.name != "replication" else folder.parent.name)
    if rerun is not None:
        premise, seeds = rerun[2], rerun[3]
        held_out = folder.name == "replication"
        for c in config.conditions:
            allowed[c] |= {len(seeds)} if (c in premise and not held_out) else set()
    stops = _rows(folder / "reward_fit_stops.csv")
    assert {r["condition"] for r in stops} <= set(config.conditions)
    trained_again = set(rerun[1]) if rerun is not None else set(config.conditions)
    assert trained_again <= {r["condition"] for r in stops}
    for row in stops:
        n = int(row["runs"])
        assert n == int(row["complete_runs"]) and n in allowed[row["condition"]], row
        per_round = 1 if row["condition"] == "preference" else len(config.tasks[0].weights)
        most = n * rounds * per_round
        if row["condition"].endswith("no_inheritance"):  # an objective no answer labelled
            assert int(row["fits"]) <= most               # is not fitted that round
        else:
            assert int(row["fits"]) == most
    assert list(STOP_FIELDS) == list(_rows(folder / "reward_fit_stops.csv")[0])


def test_the_fit_audit_reproduces_table_one_and_the_docs_say_what_it_found():
    """The audit re-ran Table I's first seeds: every evaluation is the committed one, so its
    fit records are those runs' own; docs/mosaic.md states its counts."""
    audit = _rows(RESULTS / "mosaic_policies_fit_audit" / "curves.csv")
    seeds = {r["seed"] for r in audit}
    table_one = {(r["condition"], r["seed"], r["timestep"], r["objective"]): r["value"]
                 for r in _rows(RESULTS / "mosaic_policies" / "curves.csv") if r["seed"] in seeds}
    assert len(audit) == len(table_one)
    for r in audit:
        assert r["value"] == table_one[(r["condition"], r["seed"], r["timestep"],
                                        r["objective"])], r
    stops = {r["condition"]: r for r in _rows(RESULTS / "mosaic_policies_fit_audit"
                                               / "reward_fit_stops.csv")}
    assert float(stops["preference"]["converged_share"]) == 1.0
    for cond in ("mosaic", "weighted_mosaic"):
        assert float(stops[cond]["converged_share"]) < 0.1
        assert float(stops[cond]["last_round_converged_share"]) == 0.0
    page = " ".join((RESULTS.parent / "mosaic.md").read_text().split())
    assert "208 of 208 w·R evaluations identical" in page and len(audit) == 208 * 7


def test_the_docs_read_of_inheritance_at_eighty_seeds_is_its_tests():
    folder = RESULTS / "mosaic_policies_inheritance_powered"
    (test,) = [t for t in _rows(folder / "tests.csv") if t["family"] == "primary"]
    assert (test["verdict"], test["n"]) == ("worse", "80")
    (claim,) = [c for c in _rows(folder / "replication_claims.csv")
                if c["metric"] == "normalized_return"]
    assert (claim["claim"], claim["other_verdict"], claim["other_n"], claim["status"]) == (
        "worse", "undecided", "40", "not replicated")
    held = _rows(folder / "replication" / "metrics.csv")
    assert sorted({int(r["seed"]) for r in held}) == list(range(1300, 1340))
    page = " ".join((RESULTS.parent / "mosaic.md").read_text().split())
    diff = (f"{float(test['mean_diff']):+.2f} [{float(test['ci_low']):+.2f}, "
            f"{float(test['ci_high']):+.2f}]")
    other = (f"{float(claim['other_mean_diff']):+.2f} [{float(claim['other_ci_low']):+.2f}, "
             f"{float(claim['other_ci_high']):+.2f}]")
    assert f"Read (n = 80): without inheritance is `worse` than with it, {diff}" in page
    assert f"the difference is `undecided`, {other}" in page


def test_the_per_session_rerun_of_the_audit_moved_only_weighted_mosaic():
    from prefenvs.experiments.mosaic.policies.rerun import rerun_shift

    before = _rows(RESULTS / "mosaic_policies_fit_audit" / "metrics.csv")
    folder = RESULTS / "mosaic_policies_fit_audit_schema3"
    after = _rows(folder / "metrics.csv")
    contrasts = read_yaml(folder / "config.yaml").get("contrasts") or [
        list(c) for c in MosaicPoliciesConfig.model_fields["contrasts"].default]
    expected = rerun_shift(before, after, contrasts)
    committed = _rows(folder / "shift.csv")
    assert len(committed) == len(expected)
    for got, want in zip(committed, expected, strict=True):
        assert all(_same(got[k], want[k]) for k in want), (got, want)
    moved = {r["row"] for r in expected if r["changed"]}
    assert moved == {"weighted_mosaic", "weighted_mosaic - preference", "weighted_mosaic - mosaic"}
    fits = _rows(folder / "reward_fits.csv")  # every run's own teacher gave all 60 answers
    last = {}
    for f in fits:
        key = (f["condition"], f["seed"])
        last[key] = max(last.get(key, 0), int(f["answers"]))
    assert len(last) == 32 and set(last.values()) == {60}
    page = " ".join((RESULTS.parent / "mosaic.md").read_text().split())
    top = max(float(r["max_abs_shift"]) for r in expected)
    assert f"by up to {top:.2f} on one seed" in page


def test_the_budget_probe_shows_sac_at_its_plateau_from_step_4000():
    from prefenvs.experiments.mosaic.policies.curves import mean_curves, normalized_by_step

    folder = RESULTS / "mosaic_policies_budget_probe"
    curves = _rows(folder / "curves.csv")
    rows = mean_curves(curves, "prefenvs/SocialNav-v0")
    for path, expected in ((folder / "mean_curves.csv", rows),
                           (folder / "mean_curves_by_step.csv", normalized_by_step(rows))):
        committed = _rows(path)
        assert len(committed) == len(expected)
        for got, want in zip(committed, expected, strict=True):
            assert all(_same(got[k], want[k]) for k in want), (got, want)
    sac = {r["timestep"]: r["normalized"] for r in rows if r["condition"] == "sac"}
    late = [v for step, v in sac.items() if step >= 4000]
    assert min(late) > 0.98 and max(sac) == 20000
    page = " ".join((RESULTS.parent / "mosaic.md").read_text().split())
    assert f"stays between {min(late):.3f} and 1 of it from step 4,000" in page


def test_the_docs_read_of_table_one_at_twenty_thousand_steps_is_its_tests():
    folder = RESULTS / "mosaic_policies_20k"
    (test,) = [t for t in _rows(folder / "tests.csv") if t["family"] == "primary"]
    assert (test["condition"], test["baseline"], test["verdict"], test["n"]) == (
        "mosaic_no_highlights", "preference", "equivalent", "34")
    (claim,) = [c for c in _rows(folder / "replication_claims.csv")
                if c["metric"] == "normalized_return"]
    assert (claim["other_verdict"], claim["other_n"], claim["status"]) == (
        "undecided", "17", "not replicated")
    held = _rows(folder / "replication" / "metrics.csv")
    assert sorted({int(r["seed"]) for r in held}) == list(range(1740, 1757))
    (power,) = _rows(folder / "power.csv")
    page = " ".join((RESULTS.parent / "mosaic.md").read_text().split())
    diff = (f"{float(test['mean_diff']):+.2f} [{float(test['ci_low']):+.2f}, "
            f"{float(test['ci_high']):+.2f}]").replace("+-", "-")
    other = (f"{float(claim['other_mean_diff']):+.2f} [{float(claim['other_ci_low']):+.2f}, "
             f"{float(claim['other_ci_high']):+.2f}]")
    assert f"`equivalent` within ±0.1 ({diff}, n = 34)" in page
    assert f"`undecided`, {other} (n = 17)" in page
    assert f"`replication_power` for a difference of the bound was {power['replication_power']}" \
        in page


@pytest.mark.parametrize("name", [n for n in RERUNS if (RESULTS / n / "shift.csv").is_file()])
def test_each_decoupled_rerun_kept_its_premise_and_its_shift_tables_regenerate(name):
    """The declared premise: the earlier conditions' re-trained runs end where the coupled
    run's did, on every metric; the shift tables are what the two runs' metrics give."""
    from prefenvs.experiments.mosaic.policies.rerun import rerun_shift

    source, _, premise, seeds = RERUNS[name]
    before, after = RESULTS / source, RESULTS / name
    contrasts = read_yaml(after / "config.yaml").get("contrasts") or [
        list(c) for c in MosaicPoliciesConfig.model_fields["contrasts"].default]
    for old, new, table, only in ((before, after, "shift.csv", None),
                                  (before, after, "premise_shift.csv", seeds),
                                  (before / "replication", after / "replication", "shift.csv",
                                   None)):
        expected = rerun_shift(_rows(old / "metrics.csv"), _rows(new / "metrics.csv"),
                               contrasts, seeds=only)
        committed = _rows(new / table)
        assert len(committed) == len(expected), (name, table)
        for got, want in zip(committed, expected, strict=True):
            assert all(_same(got[k], want[k]) for k in want), (name, table, got, want)
    old_rows, new_rows = _rows(before / "metrics.csv"), _rows(after / "metrics.csv")
    for metric in ("normalized_return", "weighted_total", "total"):
        rows = {r["row"]: r for r in rerun_shift(old_rows, new_rows, [], metric=metric,
                                                 seeds=seeds)}
        for condition in premise:
            assert (rows[condition]["n"], rows[condition]["changed"]) == (len(seeds), 0), (
                name, metric, condition)


def test_the_docs_read_of_the_other_decoupled_reruns_is_their_shift_tables():
    """docs/mosaic.md: nothing moved in the inheritance and weight-estimate re-runs."""
    names = ["mosaic_policies_inheritance_decoupled",
             "mosaic_policies_inheritance_powered_decoupled", "mosaic_policies_weights_decoupled"]
    for name in names:
        for table in (RESULTS / name / "shift.csv", RESULTS / name / "premise_shift.csv",
                      RESULTS / name / "replication" / "shift.csv"):
            assert {r["changed"] for r in _rows(table)} == {"0"}, table
    moved = {r["row"] for r in _rows(RESULTS / "mosaic_policies_decoupled" / "shift.csv")
             if r["changed"] != "0"}
    assert moved == {"weighted_mosaic", "weighted_mosaic - preference",
                     "weighted_mosaic - mosaic"}
    page = " ".join((RESULTS.parent / "mosaic.md").read_text().split())
    assert "the coupling changed nothing in these three runs" in page
    assert "only Table I's Weighted MOSAIC runs were moved by it" in page
