"""``prefenvs run --list-metrics``: each kind's declared metrics are what its runs write."""

import pytest

from prefenvs.experiments.cli import main
from prefenvs.experiments.config import FrontConfig
from prefenvs.experiments.front import run_front_experiment
from prefenvs.experiments.registry import experiment_kind
from prefenvs.experiments.sweep import read_metrics


def test_front_declares_the_metrics_its_metrics_csv_holds(tmp_path):
    config = FrontConfig.model_validate({"demo": {"n": 40},
                                         "optimizer": {"n_evals": 40, "pop_size": 20}})
    run = run_front_experiment(config, tmp_path, verbose=0)
    written = read_metrics(run.out_dir / "metrics.csv")
    assert set(experiment_kind("front").metrics) == set(written)


def test_list_metrics_prints_every_kind_and_exits(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["run", "--list-metrics"])
    assert stop.value.code == 0
    lines = capsys.readouterr().out.splitlines()
    assert "pebble: feedback, labeled_feedback, eval_return, success_rate" in lines
    (front,) = [line for line in lines if line.startswith("front: ")]
    assert "elmap/hypervolume" in front


def test_list_metrics_of_an_unknown_kind_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["run", "--list-metrics", "pebbles"])
    assert stop.value.code == 2
    assert "unknown experiment kind 'pebbles'" in capsys.readouterr().err
