"""A run folder has one owner and nothing outside it is touched: `prefenvs run` locks it as
sweeps do, refuses a folder holding symbolic links, and refuses `--out` values that cannot be
a run folder with a clear error instead of a traceback."""

from __future__ import annotations

import fcntl
import re
import sqlite3

import pytest
import yaml

from oracles.errors import RunFolderBusy, RunFolderError
from prefenvs.experiments.cli import main
from prefenvs.experiments.registry import run_experiment

FRONT = ("experiment: front\ndemo:\n  n: 20\noptimizer:\n  n_evals: 16\n  pop_size: 8\n")


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "front.yaml"
    path.write_text(FRONT)
    return path


def test_a_run_folder_in_use_is_refused_with_run_folder_busy(tmp_path, config, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "labels.sqlite").write_text("someone's answers")
    with (tmp_path / "out.lock").open("a+") as fh:  # what a live `prefenvs run` holds
        fcntl.flock(fh, fcntl.LOCK_EX)
        fh.write("4242")
        fh.flush()
        with pytest.raises(RunFolderBusy, match="is in use by process 4242; it was left "
                                                "untouched"):
            run_experiment(config, out, verbose=0)
        assert main(["run", str(config), "--out", str(out), "-q"]) == 2
    assert "in use by process 4242" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["labels.sqlite"]
    assert (out / "labels.sqlite").read_text() == "someone's answers"
    run_experiment(config, out, verbose=0)  # the lock goes with its holder
    assert (out / "summary.md").is_file()


def _plant(out, name, target):
    (out / name).parent.mkdir(parents=True, exist_ok=True)
    (out / name).symlink_to(target)


def test_a_planted_summary_link_is_refused_and_its_target_untouched(tmp_path, config):
    out, victim = tmp_path / "out", tmp_path / "outside" / "victim.txt"
    victim.parent.mkdir()
    victim.write_text("mine")
    out.mkdir()
    _plant(out, "summary.md", victim)
    with pytest.raises(RunFolderError, match=r"holds a symbolic link .*summary.md -> "):
        run_experiment(config, out, verbose=0)
    assert victim.read_text() == "mine"
    assert main(["run", str(config), "--out", str(out), "-q"]) == 2
    assert victim.read_text() == "mine"


def test_linked_checkpoints_and_stores_are_refused(tmp_path, config):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "ckpt-000000001").mkdir()
    other = tmp_path / "study" / "labels.sqlite"
    other.parent.mkdir()
    sqlite3.connect(other).close()
    for name, target in [("checkpoints/seed0", elsewhere), ("labels.sqlite", other)]:
        out = tmp_path / f"out-{name.replace('/', '-')}"
        out.mkdir()
        _plant(out, name, target)
        with pytest.raises(RunFolderError, match="symbolic link"):
            run_experiment(config, out, verbose=0)
    assert (elsewhere / "ckpt-000000001").is_dir()
    out = tmp_path / "linked"
    out.symlink_to(elsewhere)
    from prefenvs.experiments.config import load_config
    from prefenvs.experiments.front import run_front_experiment

    with pytest.raises(RunFolderError, match="is a symbolic link"):
        run_front_experiment(load_config(config), out, verbose=0)  # any runner, not only `run`


def test_empty_out_is_an_error_not_the_working_folder(tmp_path, config, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as stop:
        main(["run", str(config), "--out", ""])
    assert stop.value.code == 2
    assert "--out: must name a run folder, got an empty path" in capsys.readouterr().err
    with pytest.raises(RunFolderError, match="is empty"):
        run_experiment(config, "", verbose=0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["front.yaml"]


@pytest.mark.parametrize("out, message", [
    ("afile", "exists and is not a folder"),
    ("afile/sub", "lies below .*afile, which is a file"),
    ("/proc/x", "cannot create the run folder /proc/x"),
])
def test_out_that_cannot_be_a_folder_is_one_clear_line(tmp_path, config, monkeypatch, capsys,
                                                      out, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("keep")
    assert main(["run", str(config), "--out", out, "-q"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.splitlines()) == 1
    assert re.search(message, err), err
    assert main(["front", "synthetic:reach", "--out", out, "-q", "--evals", "8",
                 "--pop-size", "4"]) == 2
    assert re.search(message, capsys.readouterr().err)
    assert (tmp_path / "afile").read_text() == "keep"


def test_a_relative_out_is_resolved_against_the_working_folder(tmp_path, config, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run_experiment(config, "rel/out", verbose=0) == tmp_path / "rel" / "out"
    assert (tmp_path / "rel" / "out" / "summary.md").is_file()


def test_a_resumable_run_takes_more_seeds_but_not_fewer_or_other_settings(tmp_path):
    """Adding seeds after a power analysis resumes the run; any other change is refused."""
    from oracles.errors import ConfigError
    from prefenvs.experiments.feedback_kinds import FeedbackKindsConfig
    from prefenvs.experiments.runs import claim_run_folder, start_run_folder

    def make(**changes):
        return FeedbackKindsConfig.model_validate({
            "tasks": [{"env_id": "Pendulum-v1"}], "kinds": ["comparison"], "budgets": [4],
            "seeds": [0, 1, 2], **changes})

    out = tmp_path / "run"
    start_run_folder(out, make())
    assert claim_run_folder(out, make(seeds=[0, 1, 2, 3, 4]), resumable=True) == ("resume",
                                                                                   None)
    with pytest.raises(ConfigError, match="another config"):
        claim_run_folder(out, make(seeds=[0, 1]), resumable=True)  # a seed dropped
    with pytest.raises(ConfigError, match="another config"):
        claim_run_folder(out, make(seeds=[0, 1, 2, 3], budgets=[8]), resumable=True)


def test_a_feedback_kinds_run_also_takes_more_budgets_and_kinds(tmp_path):
    """A ladder rung or a kind added to a feedback_kinds run resumes it (each run is one
    (task, kind, budget, seed)); a removed one, or a changed setting beside it, is refused."""
    from oracles.errors import ConfigError
    from prefenvs.experiments.feedback_kinds import FeedbackKindsConfig
    from prefenvs.experiments.runs import claim_run_folder, start_run_folder

    def make(**changes):
        return FeedbackKindsConfig.model_validate({
            "tasks": [{"env_id": "Pendulum-v1"}], "kinds": ["comparison", "rating"],
            "budgets": [8], "seeds": [0, 1, 2], **changes})

    out = tmp_path / "run"
    start_run_folder(out, make())
    grown = make(budgets=[4, 8], kinds=["comparison", "choice", "rating"], seeds=[0, 1, 2, 3])
    assert claim_run_folder(out, grown, resumable=True) == ("resume", None)
    for changed in (make(budgets=[4]), make(kinds=["comparison"]),
                    make(budgets=[4, 8], total_timesteps=500)):
        with pytest.raises(ConfigError, match="another config"):
            claim_run_folder(out, changed, resumable=True)


def test_a_folder_from_before_a_setting_existed_resumes_with_its_default(tmp_path):
    """A config.yaml without a key that a later version added (here ``minutes``) is read with
    that key's default, so the folder resumes and may grow it."""
    from prefenvs.experiments.feedback_kinds import FeedbackKindsConfig
    from prefenvs.experiments.runs import claim_run_folder, start_run_folder

    config = FeedbackKindsConfig.model_validate({
        "tasks": [{"env_id": "Pendulum-v1"}], "kinds": ["comparison"], "budgets": [8],
        "seeds": [0, 1, 2]})
    out = tmp_path / "run"
    start_run_folder(out, config)
    saved = yaml.safe_load((out / "config.yaml").read_text())
    del saved["minutes"]
    (out / "config.yaml").write_text(yaml.safe_dump(saved))
    assert claim_run_folder(out, config, resumable=True) == ("resume", None)
    grown = config.model_copy(update={"minutes": [6]})
    assert claim_run_folder(out, grown, resumable=True) == ("resume", None)
