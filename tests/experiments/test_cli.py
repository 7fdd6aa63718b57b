import subprocess
import sys

import numpy as np
import pytest

from prefenvs.elmap import ParetoFront
from prefenvs.elmap.synthetic import synthetic_demo
from prefenvs.experiments.cli import main


@pytest.mark.parametrize("command", [[], ["demo"], ["front"], ["run"]])
def test_help(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([*command, "--help"])
    assert exc.value.code == 0
    assert "usage: prefenvs" in capsys.readouterr().out


def test_console_script_is_installed():
    out = subprocess.run([sys.executable, "-m", "prefenvs.experiments.cli", "front", "--help"],
                         capture_output=True, text=True, check=True).stdout
    assert "DEMO_FILE" in out and "--evals" in out


def test_demo_runs_the_option_sessions(tmp_path):
    assert main(["demo", "--out", str(tmp_path), "--evals", "100", "--pop-size", "50", "-q"]) == 0
    for name in ["config.yaml", "summary.md", "sessions.csv", "labels.sqlite",
                 "session_paper_0.png", "session_infogain_1.png"]:
        assert (tmp_path / name).stat().st_size > 0, name
    assert "estimate" in (tmp_path / "summary.md").read_text()
    assert "n_evals: 100" in (tmp_path / "config.yaml").read_text()


def test_front_writes_front_figures_summary(tmp_path):
    path = tmp_path / "demo.npy"
    np.save(path, synthetic_demo("reach", n=80))
    out = tmp_path / "run"
    assert main(["front", str(path), "--out", str(out), "--evals", "200", "--pop-size", "40",
                 "-q"]) == 0
    for name in ["config.yaml", "front.npz", "front.csv", "metrics.csv", "summary.md",
                 "reproductions.png", "front_3d.png", "front_parallel.png"]:
        assert (out / name).stat().st_size > 0, name
    assert ParetoFront.load(out / "front.npz").n_evals == 200
    assert "non-dominated reproductions" in (out / "summary.md").read_text()


def test_front_on_a_file(tmp_path):
    path = tmp_path / "demo.npy"
    np.save(path, synthetic_demo("push", n=120))
    out = tmp_path / "run"
    assert main(["front", str(path), "--out", str(out), "--n", "60", "--evals", "100",
                 "--pop-size", "20", "-q"]) == 0
    front = ParetoFront.load(out / "front.npz")
    assert front.demo.shape == (60, 3)
    extrema = np.r_[front.demo.argmin(axis=0), front.demo.argmax(axis=0)]  # the paper's set
    np.testing.assert_array_equal(front.key_points, np.unique(np.r_[0, 59, extrema]))
    assert main(["front", str(path), "--out", str(tmp_path / "ends"), "--n", "60", "--evals",
                 "100", "--pop-size", "20", "--key-points", "ends", "-q"]) == 0
    np.testing.assert_array_equal(ParetoFront.load(tmp_path / "ends" / "front.npz").key_points,
                                  [0, 59])


def test_front_bad_file_is_a_clean_error(tmp_path, capsys):
    assert main(["front", str(tmp_path / "missing.npy"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "prefenvs front: error:" in err and "missing.npy" in err


def test_run_bad_config_is_a_clean_error(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("experiment: front\noptimizer:\n  pop: 3\n")
    assert main(["run", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert "unknown key 'optimizer.pop'" in capsys.readouterr().err


def test_run_dispatches_on_experiment_key(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("experiment: front\noptimizer:\n  n_evals: 60\n  pop_size: 20\n")
    assert main(["run", str(cfg), "--out", str(tmp_path / "o"), "-q"]) == 0
    assert ParetoFront.load(tmp_path / "o" / "front.npz").n_evals == 60


def test_run_unknown_experiment(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("experiment: juggling\n")
    assert main(["run", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert "key 'experiment' must be one of" in capsys.readouterr().err
