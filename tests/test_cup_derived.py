"""docs/results/cup_start.csv and cup_vs_paper.csv are what the committed data gives."""

import math

import pytest


@pytest.fixture
def cup_derived(load_script):
    return load_script("tools/cup_derived.py")


def test_the_committed_files_are_what_the_data_gives(cup_derived):
    assert cup_derived.main(["--check"]) == 0


def test_the_paper_cis_by_hand(cup_derived):
    rows = {(r["study"], r["metric"], r["condition"]): r for r in cup_derived.paper_rows()
            if r["source"] == "paper"}
    # Study 2, PIBB's first hit: M = 24.07, SD = 14.74, 30 runs; t(29, .975) = 2.0452
    r = rows[("Study 2", "first hit", "absolute")]
    assert r["n"] == 30
    assert r["ci_low"] == pytest.approx(24.07 - 2.0452 * 14.74 / math.sqrt(30), abs=1e-3)
    # Study 1: 30 participants read as 15 per condition; t(14, .975) = 2.1448
    r = rows[("Study 1", "hit ratio", "preference")]
    assert r["n"] == 15
    assert r["ci_high"] == pytest.approx(0.3 + 2.1448 * 0.17 / math.sqrt(15), abs=1e-3)


def test_the_start_record_is_the_start_file(cup_derived):
    from prefenvs.envs.cup_and_ball import load_start

    start = load_start()
    fields = {r["field"]: r["value"] for r in cup_derived.start_rows() if r["field"] != "log"}
    assert fields["ray"] == int(start["ray"])
    assert fields["cost_m"] == pytest.approx(float(start["cost0"]), abs=1e-6)
    assert [r["value"] for r in cup_derived.start_rows() if r["field"] == "log"] == \
        [str(line) for line in start["log"]]


def test_check_fails_on_a_stale_file(cup_derived, tmp_path, monkeypatch, capsys):
    stale = tmp_path / "cup_vs_paper.csv"
    stale.write_text(cup_derived.PAPER_OUT.read_text().replace("24.07", "24.08", 1))
    monkeypatch.setattr(cup_derived, "PAPER_OUT", stale)
    assert cup_derived.main(["--check"]) == 1
    assert "is not what the committed data gives" in capsys.readouterr().err


def test_study1_at_the_papers_size_by_hand(cup_derived):
    """The first 15 seeds per condition of cup_study1, a miss counted as the budget, by pandas
    and scipy's Mann-Whitney U (two-sided), not by the tool's code."""
    import pandas as pd
    import yaml
    from scipy import stats

    run = cup_derived.STUDY1
    budget = yaml.safe_load((run / "config.yaml").read_text())["max_rollouts"]
    runs = pd.read_csv(run / "metrics.csv")
    rows = {(r["metric"], r["condition"]): r for r in cup_derived.paper_rows()
            if r["source"].startswith("cup_study1")}
    for metric, column in (("first hit", "first_hit"), ("hit ratio", "hit_ratio")):
        values = {}
        for condition in ("absolute", "preference"):
            first = runs[runs["condition"] == condition].sort_values("seed").head(15)
            values[condition] = first[column].fillna(budget).to_numpy(dtype=float)
            assert rows[(metric, condition)]["mean"] == pytest.approx(
                values[condition].mean(), abs=1e-6)
        p = stats.mannwhitneyu(values["absolute"], values["preference"],
                               alternative="two-sided").pvalue
        assert rows[(metric, "absolute")]["rank_sum_p"] == pytest.approx(p, rel=1e-5)
