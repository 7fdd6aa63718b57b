import csv
import json
import math

import numpy as np
import pytest
from scipy import stats

from oracles.errors import ConfigError
from prefenvs.experiments.report import read_curves, write_report
from prefenvs.experiments.stats import compare_samples, summarize
from prefenvs.experiments.sweep import SweepConfig, read_metrics
from prefenvs.experiments.sweep.config import CurvesConfig
from prefenvs.experiments.sweep.runner import write_sweep_files

T975_3 = 3.182446305284263  # Student t quantile 0.975 with 3 degrees of freedom (tables)


def test_summarize_closed_form():
    n, mean, sd, lo, hi = summarize([1.0, 2.0, 3.0, 4.0])
    assert (n, mean) == (4, 2.5)
    assert sd == pytest.approx(math.sqrt(5 / 3))
    assert (lo, hi) == pytest.approx((2.5 - T975_3 * sd / 2, 2.5 + T975_3 * sd / 2))
    one = summarize([7.0])
    assert one[:2] == (1, 7.0) and all(math.isnan(v) for v in one[2:])


def test_tests_closed_form():
    a, b = [1.0, 2.0, 3.0], [4.0, 5.0, 6.0]
    # rank-sum: R_a = 6, E = n_a (n + 1) / 2 = 10.5, Var = n_a n_b (n + 1) / 12 = 5.25
    z = (6 - 10.5) / math.sqrt(5.25)
    stat, p = compare_samples(a, b, "ranksums")
    assert stat == pytest.approx(z) and p == pytest.approx(math.erfc(abs(z) / math.sqrt(2)))
    # Student t: pooled variance 1, t = -3 / sqrt(2/3), 4 degrees of freedom
    stat, p = compare_samples(a, b, "ttest")
    assert stat == pytest.approx(-3 / math.sqrt(2 / 3))
    assert p == pytest.approx(2 * stats.t.sf(3 / math.sqrt(2 / 3), 4))
    stat, p = compare_samples(a, b, "ttest", alternative="less")
    assert p == pytest.approx(stats.t.sf(3 / math.sqrt(2 / 3), 4))
    with pytest.raises(ValueError, match="test must be one of"):
        compare_samples(a, b, "wilcoxon")


def _fake_sweep(tmp_path, values, curves=None):
    """A sweep folder written by hand: two conditions of a one-factor grid."""
    sweep = SweepConfig.model_validate({
        "name": "fake", "base": {"experiment": "front"},
        "grid": {"optimizer.algorithm": ["nsga2", "nsga3"]},
        "seeds": {"keys": "optimizer.seed", "count": len(values["nsga2"])},
        "report": {"metrics": ["m/score"], "tests": [
            {"metric": "m/score", "test": "welch", "factor": "optimizer.algorithm"}]},
    })
    specs, records = [], []
    for index, (algorithm, scores) in enumerate(values.items()):
        for seed, score in enumerate(scores):
            run_id = f"c{index}-{algorithm}/seed{seed}"
            spec = {"run_id": run_id, "condition_index": index,
                    "condition": f"optimizer.algorithm={algorithm}", "seed": seed,
                    "factors": {"optimizer.algorithm": algorithm}, "config_hash": f"h{run_id}"}
            specs.append(spec)
            records.append(spec | {"run_dir": f"runs/{run_id}", "status": "ok",
                                   "metrics": {"m/score": score, "m/name": "text"}})
            if curves is not None:
                run_dir = tmp_path / "runs" / run_id
                run_dir.mkdir(parents=True)
                x, y = curves(index, seed)
                with (run_dir / "progress.csv").open("w", newline="") as fh:
                    writer = csv.writer(fh)
                    writer.writerow(["time/total_timesteps", "rollout/ep_rew_mean"])
                    writer.writerows(zip(x, y, strict=True))
    return sweep, specs, records


def _write(tmp_path, sweep, specs, records):
    class _Spec:  # write_sweep_files takes RunSpec objects; only to_dict is used
        def __init__(self, d):
            self.d = d

        def to_dict(self):
            return self.d

    write_sweep_files(sweep, {"experiment": "front"}, [_Spec(s) for s in specs], tmp_path)
    with (tmp_path / "runs.jsonl").open("w") as fh:
        for record in records:
            fh.write(json.dumps(record) + "\n")


def test_report_tables_tests_and_failures(tmp_path):
    values = {"nsga2": [1.0, 2.0, 3.0, 4.0], "nsga3": [2.0, 4.0, 6.0, 9.0]}
    sweep, specs, records = _fake_sweep(tmp_path, values)
    stale = records[0] | {"config_hash": "old", "metrics": {"m/score": 100.0}}
    failed = records[1] | {"status": "failed", "error": "RuntimeError: boom", "metrics": {}}
    late_failure = records[2] | {"status": "failed", "error": "RuntimeError: late"}
    records = [stale, failed, *records, late_failure]  # ok after failure wins; so does ok before
    _write(tmp_path, sweep, specs, records)
    report = write_report(tmp_path)
    by_condition = {s.condition: s for s in report.summaries}
    for algorithm, scores in values.items():
        s = by_condition[f"optimizer.algorithm={algorithm}"]
        assert s.n == 4 and s.mean == pytest.approx(np.mean(scores))
        assert s.sd == pytest.approx(np.std(scores, ddof=1))
        assert s.ci_high - s.mean == pytest.approx(T975_3 * s.sd / 2)
    (test,) = report.tests
    expected = stats.ttest_ind(values["nsga2"], values["nsga3"], equal_var=False)
    assert (test.a, test.b, test.n_a, test.n_b) == ("nsga2", "nsga3", 4, 4)
    assert test.pvalue == pytest.approx(expected.pvalue)
    text = report.markdown.read_text()
    assert "| optimizer.algorithm=nsga2 | 4 | 2.5 | 1.291 | [0.4457, 4.554] |" in text
    assert "Welch t" in text and "Failed runs" not in text and "8 ok, 0 failed" in text
    assert (tmp_path / "box_m_score.png").stat().st_size > 0
    rows = list(csv.DictReader((tmp_path / "aggregate.csv").open()))
    assert [float(r["mean"]) for r in rows] == pytest.approx([2.5, 5.25])

    # a run whose only record is a failure is reported with its error
    only_failed = [r for r in records if r["run_id"] != specs[-1]["run_id"]]
    only_failed.append(specs[-1] | {"run_dir": "x", "status": "failed", "metrics": {},
                                    "error": "ValueError: bad"})
    _write(tmp_path, sweep, specs, only_failed)
    text = write_report(tmp_path).markdown.read_text()
    assert "7 ok, 1 failed" in text and f"`{specs[-1]['run_id']}`: ValueError: bad" in text


def test_learning_curves_mean_and_band(tmp_path):
    # condition 0: identical x, y = (seed + 1) x; condition 1: different x per run, y = 2x
    def curves(index, seed):
        if index == 0:
            x = np.arange(5.0)
            return x, (seed + 1) * x
        x = np.array([0.0, 2.0, 4.0]) if seed == 0 else np.array([0.0, 1.0, 3.0, 5.0])
        return x, 2 * x

    sweep, specs, records = _fake_sweep(
        tmp_path, {"nsga2": [1.0, 2.0, 3.0], "nsga3": [3.0, 4.0, 5.0]}, curves)
    _write(tmp_path, sweep, specs, records)
    report = write_report(tmp_path)
    first, second = report.curves
    assert first.name == "rollout/ep_rew_mean" and first.n_runs == 3
    np.testing.assert_allclose(first.mean, 2 * np.arange(5.0))
    ys = [k * np.arange(5.0) for k in (1, 2, 3)]
    half = stats.t.ppf(0.975, 2) * np.std(ys, axis=0, ddof=1) / math.sqrt(3)
    np.testing.assert_allclose(first.high - first.mean, half)
    assert second.x[0] == 0.0 and second.x[-1] == 4.0  # the range both runs cover
    np.testing.assert_allclose(second.mean, 2 * second.x)
    np.testing.assert_allclose(second.high, second.mean)  # identical runs: zero width
    assert (tmp_path / "curve_rollout_ep_rew_mean.png").stat().st_size > 0


def test_report_of_a_non_sweep_folder_is_a_clean_error(tmp_path):
    with pytest.raises(ConfigError, match="not a sweep folder"):
        write_report(tmp_path)


def test_read_metrics_layouts(tmp_path):
    path = tmp_path / "metrics.csv"
    path.write_text("metric,value\nelmap/hypervolume,0.5\nelmap/name,nsga2\n")
    assert read_metrics(path) == {"elmap/hypervolume": 0.5, "elmap/name": "nsga2"}
    path.write_text("step,metric,value\n0,r,1\n10,r,3\n0,q,5\n")
    assert read_metrics(path) == {"r": 3.0, "q": 5.0}
    # a learning table with two seeds in one run (as the pebble kind writes): last step
    path.write_text("seed,timestep,feedback,eval_return\n0,10,5,1.0\n0,20,10,2.0\n"
                    "1,10,5,3.0\n1,20,10,6.0\n")
    assert read_metrics(path) == {"feedback": 10.0, "eval_return": 4.0}
    # one row per run of a study (as the cup-and-ball kind writes): column means
    path.write_text("condition,seed,first_hit,hit_ratio\nA,0,3,0.5\nA,1,,0.25\n")
    assert read_metrics(path) == {"first_hit": 3.0, "hit_ratio": 0.375}


def test_curves_from_a_learning_table_average_seeds(tmp_path):
    (tmp_path / "metrics.csv").write_text(
        "seed,timestep,eval_return\n0,20,2.0\n0,10,1.0\n1,10,3.0\n1,20,6.0\n")
    curves = read_curves(tmp_path, CurvesConfig())
    x, y = curves["eval_return"]
    np.testing.assert_array_equal(x, [10.0, 20.0])
    np.testing.assert_allclose(y, [2.0, 4.0])


def test_report_of_a_metric_the_runs_lack_is_an_error_listing_what_they_have(tmp_path):
    values = {"nsga2": [1.0, 2.0], "nsga3": [3.0, 4.0]}
    sweep, specs, records = _fake_sweep(tmp_path, values)
    sweep = sweep.model_copy(update={"report": sweep.report.model_copy(
        update={"metrics": ["pebble/true_return"], "tests": []})})
    _write(tmp_path, sweep, specs, records)
    with pytest.raises(ConfigError, match=r"pebble/true_return.*the runs have: \['m/score'\]"):
        write_report(tmp_path)
    assert not (tmp_path / "report.md").exists()  # no report of n = 0 and "-" cells


def test_report_of_a_test_metric_the_runs_lack_is_an_error(tmp_path):
    sweep, specs, records = _fake_sweep(tmp_path, {"nsga2": [1.0, 2.0], "nsga3": [3.0, 4.0]})
    test = sweep.report.tests[0].model_copy(update={"metric": "m/typo"})
    sweep = sweep.model_copy(update={"report": sweep.report.model_copy(
        update={"metrics": [], "tests": [test]})})
    _write(tmp_path, sweep, specs, records)
    with pytest.raises(ConfigError, match="m/typo"):
        write_report(tmp_path)


def test_report_of_an_unfinished_sweep_checks_nothing_yet(tmp_path):
    sweep, specs, _ = _fake_sweep(tmp_path, {"nsga2": [1.0], "nsga3": [2.0]})
    _write(tmp_path, sweep, specs, [])
    report = write_report(tmp_path)
    assert [s.n for s in report.summaries] == [0, 0]


def test_report_gives_no_ci_or_test_below_three_runs(tmp_path):
    values = {"nsga2": [1.0, 2.0], "nsga3": [2.0, 4.0]}
    sweep, specs, records = _fake_sweep(tmp_path, values)
    _write(tmp_path, sweep, specs, records)
    report = write_report(tmp_path)
    assert all(math.isnan(s.ci_low) and math.isnan(s.ci_high) for s in report.summaries)
    assert math.isnan(report.tests[0].pvalue)
    text = report.markdown.read_text()
    assert "| optimizer.algorithm=nsga2 | 2 | 1.5 | 0.7071 | n = 2 < 3: too few for a CI or " \
        "test |" in text
    assert "| 2 | 2 | n = 2 < 3: too few for a CI or test | |" in text
