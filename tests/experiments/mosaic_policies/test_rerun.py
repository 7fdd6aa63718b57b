"""rerun_shift: how a re-run under changed code moved each condition and contrast."""

import numpy as np
import pytest
from scipy import stats

from prefenvs.experiments.mosaic.policies.rerun import rerun_shift


def _rows(values: dict[str, list[float]], task: str = "T") -> list[dict]:
    return [{"task": task, "condition": c, "seed": str(10 + i), "normalized_return": str(v)}
            for c, vs in values.items() for i, v in enumerate(vs)]


def test_shifts_and_contrasts_are_the_paired_differences():
    before = {"pref": [0.5, 0.6, 0.7, 0.8], "mosaic": [0.4, 0.5, 0.9, 0.6]}
    after = {"pref": [0.5, 0.6, 0.7, 0.8], "mosaic": [0.45, 0.5, 0.7, 0.66]}
    table = {r["row"]: r for r in rerun_shift(_rows(before), _rows(after),
                                              [["mosaic", "pref"], ["absent", "pref"]])}
    assert set(table) == {"pref", "mosaic", "mosaic - pref"}  # a contrast that did not run: none
    assert table["pref"]["changed"] == 0 and table["pref"]["shift"] == 0.0
    d = np.subtract(after["mosaic"], before["mosaic"])
    half = stats.t.ppf(0.975, 3) * d.std(ddof=1) / 2
    row = table["mosaic"]
    assert row["changed"] == 3 and row["n"] == 4
    assert row["shift"] == pytest.approx(d.mean())
    assert (row["shift_low"], row["shift_high"]) == pytest.approx((d.mean() - half,
                                                                   d.mean() + half))
    assert row["max_abs_shift"] == pytest.approx(0.2)
    contrast = table["mosaic - pref"]
    assert contrast["before"] == pytest.approx(np.mean(np.subtract(before["mosaic"],
                                                                   before["pref"])))
    assert contrast["after"] == pytest.approx(np.mean(np.subtract(after["mosaic"],
                                                                  after["pref"])))
    assert contrast["shift"] == pytest.approx(d.mean())  # pref did not move


def test_only_shared_seeds_count_and_disjoint_runs_are_an_error():
    before = _rows({"pref": [0.1, 0.2, 0.3, 0.4]})
    after = _rows({"pref": [0.1, 0.2, 0.3]})  # the re-run lacks seed 13
    (row,) = rerun_shift(before, after, [])
    assert (row["n"], row["changed"]) == (3, 0)
    with pytest.raises(ValueError, match="share no"):
        rerun_shift(before, _rows({"pref": [0.1, 0.2, 0.3]}, task="other"), [])


def test_a_seed_filter_keeps_only_those_seeds():
    before = _rows({"pref": [0.1, 0.2, 0.3, 0.4]})  # seeds 10-13
    after = _rows({"pref": [0.1, 0.2, 0.9, 0.4]})
    (row,) = rerun_shift(before, after, [], seeds=range(10, 12))
    assert (row["n"], row["changed"]) == (2, 0)
    (row,) = rerun_shift(before, after, [], seeds=[12, 13, 99])
    assert (row["n"], row["changed"]) == (2, 1)
    with pytest.raises(ValueError, match="among the seeds asked"):
        rerun_shift(before, after, [], seeds=[99])


def test_the_command_reads_a_seed_range_and_names_a_bad_one(tmp_path, capsys):
    from prefenvs.experiments.mosaic.policies.rerun import main

    with pytest.raises(SystemExit):
        main([str(tmp_path), str(tmp_path), str(tmp_path / "o.csv"), "--seeds", "523-508"])
    assert "expected FIRST-LAST" in capsys.readouterr().err
