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


# --- issue 38: contained for real ------------------------------------------------------------

def _victim(tmp_path, name="victim.txt"):
    victim = tmp_path / "outside" / name
    victim.parent.mkdir(exist_ok=True)
    victim.write_text("precious")
    return victim


def test_a_planted_lock_link_is_refused_and_its_target_untouched(tmp_path, config, capsys):
    victim = _victim(tmp_path)
    (tmp_path / "run.lock").symlink_to(victim)
    assert main(["run", str(config), "--out", str(tmp_path / "run"), "-q"]) == 2
    err = capsys.readouterr().err
    assert "run.lock is a symbolic link" in err and len(err.splitlines()) == 1
    assert victim.read_text() == "precious"
    (tmp_path / "run.lock").unlink()
    (tmp_path / "run.lock").hardlink_to(victim)  # a hard link is no plain file of its own
    with pytest.raises(RunFolderError, match="not a plain file of its own"):
        run_experiment(config, tmp_path / "run", verbose=0)
    assert victim.read_text() == "precious"


def test_a_finished_or_refused_run_leaves_no_lock(tmp_path, config):
    run_experiment(config, tmp_path / "run", verbose=0)
    assert not (tmp_path / "run.lock").exists()
    target = tmp_path / "real"
    target.mkdir()
    (tmp_path / "conclink").symlink_to(target)
    assert main(["run", str(config), "--out", str(tmp_path / "conclink"), "-q"]) == 2
    home = tmp_path / "home"  # `--out ~`: a folder holding links is refused before any lock
    home.mkdir()
    (home / ".bashrc").symlink_to(target)
    assert main(["run", str(config), "--out", str(home), "-q"]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "conclink", "front.yaml", "home", "real", "run"]


def test_a_config_refused_by_its_runner_leaves_no_folder_and_no_lock(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("experiment: front\ndemo:\n  source: missing.npy\n")
    for command in (["run", str(bad)], ["front", str(tmp_path / "missing.npy")]):
        assert main([*command, "--out", str(tmp_path / "out"), "-q"]) == 2
        assert "Traceback" not in capsys.readouterr().err
        assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]
    out = tmp_path / "other"  # a resumable kind's folder of another config: its lock goes too
    out.mkdir()
    (out / "config.yaml").write_text(yaml.safe_dump({"experiment": "pebble"}))
    assert main(["run", str(_tiny(tmp_path)), "--out", str(out), "-q"]) == 2
    assert "holds a run of another config" in capsys.readouterr().err
    assert not (tmp_path / "other.lock").exists()


@pytest.mark.parametrize("name, message", [
    ("n" * 251, r"is 256 bytes with the lock's suffix \.lock, more than the 255"),
    ("bad\udcff", "is not a UTF-8 name"),  # what Python makes of the argument bytes b"bad\xff"
])
def test_a_long_or_undecodable_out_is_one_line_and_creates_nothing(tmp_path, config, capsys,
                                                                   monkeypatch, name, message):
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(config), "--out", name, "-q"]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err
    assert "Traceback" not in err and len(err.splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["front.yaml"]
    assert main(["run", str(config), "--out", "n" * 250, "-q"]) == 0  # 255 with .lock: fine


TINY = {  # test_resume.py's: rounds at steps 100-250, each checkpointed; evaluations at 150, 300
    "experiment": "pebble", "env_id": "Pendulum-v1", "total_timesteps": 300, "seeds": [0],
    "pebble": {"max_feedback": 16, "reward_batch": 4, "num_interact": 50, "segment_len": 10,
               "unsup_steps": 50, "large_batch": 2, "reward_hidden": [8], "reward_max_epochs": 3},
    "sac": {"learning_starts": 50, "batch_size": 16, "net_arch": [8], "buffer_size": 1000,
            "device": "cpu"},
    "eval_freq": 150, "eval_episodes": 1, "workers": 1,
}


def _tiny(tmp_path, **changes):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump({**TINY, **changes}))
    return path


def test_links_planted_while_a_run_goes_are_never_written_through(tmp_path, monkeypatch):
    """Planted once checkpoints/ exists (at the first checkpoint), before metrics, figure,
    summary, model and the next checkpoints are written: each replaces the link."""
    from prefenvs.experiments.checkpoints import LearningCheckpoint

    out = tmp_path / "r"
    names = ["summary.md", "metrics.csv", "learning_curve.png", "model_seed0.zip",
             "checkpoints/seed0/latest", "checkpoints/seed0/done.json", "logs/seed0/progress.csv"]
    victims = {name: _victim(tmp_path, name.replace("/", "-")) for name in names}
    save = LearningCheckpoint.save

    def plant_then_save(self, *args, **kwargs):
        if (out / "checkpoints/seed0/latest").is_file() and not (out / "summary.md").exists():
            for name, victim in victims.items():  # at the second checkpoint
                (out / name).unlink(missing_ok=True)
                (out / name).symlink_to(victim)
        return save(self, *args, **kwargs)

    monkeypatch.setattr(LearningCheckpoint, "save", plant_then_save)
    run_experiment(_tiny(tmp_path), out, verbose=0)
    for name, victim in victims.items():  # the log was open already: its link stays unused
        assert victim.read_text() == "precious", name
        if name != "logs/seed0/progress.csv":
            assert (out / name).is_file() and not (out / name).is_symlink(), name
    assert "no evaluation" not in (out / "summary.md").read_text()


def test_a_folder_linked_away_mid_run_is_refused_and_nothing_lands_outside(tmp_path,
                                                                         monkeypatch):
    from prefenvs.experiments.checkpoints import LearningCheckpoint

    out, elsewhere = tmp_path / "r", tmp_path / "elsewhere"
    elsewhere.mkdir()
    save = LearningCheckpoint.save

    def link_then_save(self, *args, **kwargs):
        seed0 = out / "checkpoints" / "seed0"
        if seed0.is_dir() and not seed0.is_symlink():  # at the second checkpoint
            seed0.rename(out / "moved")
            seed0.symlink_to(elsewhere)
        return save(self, *args, **kwargs)

    monkeypatch.setattr(LearningCheckpoint, "save", link_then_save)
    with pytest.raises(RunFolderError, match=r"checkpoints/seed0 is a symbolic link"):
        run_experiment(_tiny(tmp_path), out, verbose=0)
    assert list(elsewhere.iterdir()) == []


def test_the_write_helpers_follow_no_link(tmp_path):
    """Each helper with a link at its file, and below a linked folder, of a run folder."""
    from prefenvs.experiments import runs

    out = tmp_path / "run"
    runs.make_folder(runs._register(out))
    victim = _victim(tmp_path)
    fig = runs.pyplot().figure()
    writers = {
        "a.csv": lambda p: runs.write_csv(p, [{"x": 1}]),
        "a.md": lambda p: runs.write_summary(p, ["# x"]),
        "a.png": lambda p: runs.save_figure(fig, p),
        "a.txt": lambda p: runs.write_text(p, "x"),
        "a.log": lambda p: runs.open_stream(p).close(),
    }
    for name, write in writers.items():
        (out / name).symlink_to(victim)
        write(out / name)
        assert not (out / name).is_symlink() and victim.read_text() == "precious", name
    (out / "b.jsonl").symlink_to(victim)
    with pytest.raises(RunFolderError, match="is a symbolic link"):
        runs.append_text(out / "b.jsonl", "x\n")
    (out / "sub").symlink_to(victim.parent)
    for name, write in writers.items():
        with pytest.raises(RunFolderError, match=r"run/sub is a symbolic link"):
            write(out / "sub" / name)
    (out / "labels.sqlite-wal").symlink_to(victim)
    with pytest.raises(RunFolderError, match="labels.sqlite-wal is a symbolic link"):
        runs.check_store_path(out / "labels.sqlite")
    assert sorted(p.name for p in victim.parent.iterdir()) == ["victim.txt"]
    assert victim.read_text() == "precious"


def test_a_ten_step_run_says_no_evaluation_yet_and_warns_at_the_end(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", str(_tiny(tmp_path)), "--out", str(out), "--set",
                 "total_timesteps=10"]) == 0
    captured = capsys.readouterr()
    summary = (out / "summary.md").read_text()
    assert "nan" not in summary and "no evaluation yet" in summary
    for leak in ("Mean of empty slice", "No artists with labels", "RuntimeWarning",
                 "UserWarning"):
        assert leak not in captured.err
    last = captured.err.strip().splitlines()
    assert "warnings during this run:" in last[-3]
    assert "total_timesteps 10 env steps hold at most 0" in last[-2]
    assert captured.out.count(str(out)) == 1  # one line names the run folder
    assert captured.out.strip().splitlines()[-1] == f"run folder: {out}"
