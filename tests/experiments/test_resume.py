"""A learning run stopped anywhere (a crash, kill -9, Ctrl-C) and run again ends exactly where an
uninterrupted run of the same seed ends: the same answers in its store, none asked twice, no
round skipped, the same final parameters; --fresh starts over and keeps the old folder."""

import collections
import csv
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from agents.pebble import PEBBLE
from oracles import LabelStore
from oracles.errors import ConfigError, LabelStoreError
from oracles.simulated.scripted import ScriptedTeacher
from prefenvs.experiments.registry import run_experiment

TINY = {
    "experiment": "pebble",
    "env_id": "Pendulum-v1",
    "total_timesteps": 300,
    "seeds": [0],
    "teacher": {"preset": "mistake"},  # a teacher that draws random numbers: its rng matters
    "pebble": {"max_feedback": 16, "reward_batch": 4, "num_interact": 50, "segment_len": 10,
               "unsup_steps": 50, "large_batch": 2, "reward_hidden": [8], "reward_max_epochs": 3},
    "sac": {"learning_starts": 50, "batch_size": 16, "net_arch": [8], "buffer_size": 1000,
            "device": "cpu"},  # the guarantee is the CPU's: CUDA kernels are not bit-stable
    "eval_freq": 150,
    "eval_episodes": 1,
    "workers": 1,
}
"""Rounds of 4 queries at steps 100 (the end of pre-training), 150, 200 and 250, each
checkpointed at the step it ends; evaluations at steps 150 and 300."""


class Crash(Exception):
    """The process dies (in the test: an exception out of the run)."""


def _outcome(out):
    """What an uninterrupted run and a resumed one must share: the answers in order, the
    evaluations, and every saved parameter of the final model."""
    from stable_baselines3.common.save_util import load_from_zip_file

    with LabelStore(out / "labels.sqlite", create=False) as store:
        answers = [(a.query_id, a.answer.to_payload()) for a in store.answers()]
    with open(out / "metrics.csv") as fh:
        rows = list(csv.DictReader(fh))
    _, params, _ = load_from_zip_file(out / "model_seed0.zip")
    return answers, rows, {f"{k}.{n}": t for k, d in params.items() for n, t in d.items()
                           if hasattr(t, "shape")}


def _assert_same_run(resumed, uninterrupted):
    answers, rows, params = resumed
    want_answers, want_rows, want_params = uninterrupted
    assert len(answers) == len(want_answers) == TINY["pebble"]["max_feedback"]  # no round lost
    assert answers == want_answers  # the same queries, answered alike, none twice
    assert rows == want_rows  # the same evaluations at the same steps
    assert params.keys() == want_params.keys()
    for name, value in params.items():  # exact on CPU: not one bit differs
        assert np.array_equal(value.cpu().numpy(), want_params[name].cpu().numpy()), name


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    folder = tmp_path_factory.mktemp("uninterrupted")
    path = folder / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    run_experiment(path, folder / "run", verbose=0)
    return path, _outcome(folder / "run")


def test_crashes_before_the_first_checkpoint_mid_round_and_between_rounds_change_nothing(
        tmp_path, monkeypatch, uninterrupted):
    path, want = uninterrupted
    out = tmp_path / "run"
    compare, on_step = ScriptedTeacher.compare, PEBBLE._on_step
    crash = {"call": None, "step": None, "calls": 0}

    def compare_or_die(self, query):
        crash["calls"] += 1
        if crash["calls"] == crash["call"]:
            raise Crash
        return compare(self, query)

    def step_or_die(self):
        if self.num_timesteps == crash["step"]:
            raise Crash
        on_step(self)

    monkeypatch.setattr(ScriptedTeacher, "compare", compare_or_die)
    monkeypatch.setattr(PEBBLE, "_on_step", step_or_die)
    latest = out / "checkpoints" / "seed0" / "latest"
    for call, step, checkpoint in [
        (2, None, None),  # in the first round, before any checkpoint: it starts over
        (7, None, "ckpt-000000100"),  # the 3rd query of round 2 (calls 1-4 replay round 1)
        (None, 230, "ckpt-000000200"),  # between rounds 3 and 4
    ]:
        crash.update(call=call, step=step, calls=0)
        with pytest.raises(Crash):
            run_experiment(path, out, verbose=0)
        assert (latest.read_text() if latest.is_file() else None) == checkpoint
        with LabelStore(out / "labels.sqlite", create=False) as store:
            assert len(store.pending()) == (call is not None)  # the query asked at the crash
    crash.update(call=None, step=None)
    run_experiment(path, out, verbose=0)
    _assert_same_run(_outcome(out), want)
    # each resume started at the step its checkpoint was written, never one later
    assert sorted(p.name for p in (out / "logs" / "seed0").glob("resumed-at-*")) == [
        "resumed-at-100", "resumed-at-200"]


def _default_sigint():
    """Give the child a terminal's SIGINT: a shell without job control starts background
    commands with SIGINT ignored, which Python then keeps (no KeyboardInterrupt)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(config, out, *more):
    return subprocess.Popen(
        [sys.executable, "-m", "prefenvs.experiments.cli", "run", str(config), "--out", str(out),
         "--quiet", *more], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=_default_sigint)


def _wait_for(proc, ready, timeout=300.0):
    deadline = time.monotonic() + timeout
    while not ready():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the run never got there"
        time.sleep(0.05)


def test_kill_9_and_ctrl_c_then_the_same_command_ends_as_an_uninterrupted_run(
        tmp_path, uninterrupted):
    path, want = uninterrupted
    out = tmp_path / "run"
    store = out / "labels.sqlite"

    def answers():
        try:
            with LabelStore(store, create=False) as labels:
                return labels.count()
        except LabelStoreError:  # not there yet, or its tables not yet made
            return 0

    proc = _start(path, out)  # kill -9 in the middle of round 2 (after its first answers)
    _wait_for(proc, lambda: answers() >= 5)
    proc.kill()
    proc.wait()

    proc = _start(path, out)  # Ctrl-C once round 3 is under way
    _wait_for(proc, lambda: answers() >= 9)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    line, = err.strip().splitlines()  # one line, no traceback
    assert line.startswith("interrupted at step ") and line.endswith(
        "; run the same command again to resume"), line
    assert int(line.split()[3].rstrip(";")) >= 150

    proc = _start(path, out)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    _assert_same_run(_outcome(out), want)


def test_a_finished_run_is_kept_and_fresh_starts_over_beside_it(tmp_path, uninterrupted):
    path, _ = uninterrupted
    out = tmp_path / "run"
    shutil.copytree(path.parent / "run", out)
    before = (out / "model_seed0.zip").stat().st_mtime_ns
    run_experiment(path, out, verbose=0)  # a finished run is not run again
    assert (out / "model_seed0.zip").stat().st_mtime_ns == before
    assert "| 0 |" in (out / "summary.md").read_text()

    # another config into the same folder is refused; --fresh keeps the old run aside
    other = tmp_path / "other.yaml"
    other.write_text(yaml.safe_dump({**TINY, "total_timesteps": 150}))
    with pytest.raises(ConfigError, match="holds a run of another config"):
        run_experiment(other, out, verbose=0)
    run_experiment(other, out, verbose=0, fresh=True)
    with LabelStore(tmp_path / "run.attempt-1" / "labels.sqlite", create=False) as store:
        assert store.count() == 16
    with LabelStore(out / "labels.sqlite", create=False) as store:
        assert store.count() == 8  # two rounds, at steps 100 and 150


def test_a_mosaic_run_resumes_from_its_answers_as_if_never_stopped(tmp_path, monkeypatch):
    from oracles import MultiObjectiveTeacher

    path = tmp_path / "mosaic.yaml"
    path.write_text(yaml.safe_dump({
        "experiment": "mosaic_ablation",
        "tasks": [{"env_id": "prefenvs/SocialNav-v0", "weights": [0.2, 0.3, 0.3, -0.1, 0.1]}],
        "conditions": ["weighted_mosaic"], "seeds": [0], "total_timesteps": 200, "workers": 1,
        "pebble": {"max_feedback": 6, "reward_batch": 2, "num_interact": 40, "segment_len": 8,
                   "unsup_steps": 32, "reward_hidden": [16], "reward_max_epochs": 3,
                   "large_batch": 2},
        "sac": {"learning_starts": 32, "batch_size": 16, "net_arch": [16], "buffer_size": 1000},
        "eval_freq": 100, "eval_episodes": 1,
    }))

    def outcome(out):
        with LabelStore(out / "labels.sqlite", create=False) as store:
            answers = [(a.query_id, a.teacher, a.answer.to_payload()) for a in store.answers()]
        return answers, (out / "metrics.csv").read_text()

    run_experiment(path, tmp_path / "straight", verbose=0)
    compare = MultiObjectiveTeacher.compare
    calls = {"n": 0}

    def dies_in_round_two(self, query):
        calls["n"] += 1
        if calls["n"] == 4:  # round 1 (2 answers) checkpointed, 1 answer of round 2
            raise Crash
        return compare(self, query)

    monkeypatch.setattr(MultiObjectiveTeacher, "compare", dies_in_round_two)
    out = tmp_path / "run"
    with pytest.raises(Crash):
        run_experiment(path, out, verbose=0)
    calls["n"] = -10**6
    run_experiment(path, out, verbose=0)
    answers, metrics = outcome(out)
    assert len(answers) == 6
    assert max(collections.Counter(a[0] for a in answers).values()) == 1
    assert {a[1] for a in answers} == {"MultiObjectiveTeacher"}
    assert (answers, metrics) == outcome(tmp_path / "straight")  # texts and returns alike


POOL = """
import sys, time
from pathlib import Path

from prefenvs.experiments.runs import map_runs


def run(i):  # a run in the worker itself, as every runner's is
    time.sleep(2)
    Path(f"{i}.done").touch()


if __name__ == "__main__":
    print("started", file=sys.stderr, flush=True)
    map_runs(run, [(i,) for i in range(6)], workers=2)
"""


def test_ctrl_c_of_a_pool_starts_no_further_run(tmp_path):
    (tmp_path / "pool.py").write_text(POOL)
    proc = subprocess.Popen([sys.executable, "pool.py"], cwd=tmp_path, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, preexec_fn=_default_sigint)
    assert proc.stderr.readline().strip() == "started"
    time.sleep(1.0)  # two runs are under way, four wait
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does
    proc.communicate(timeout=120)
    assert proc.returncode != 0  # KeyboardInterrupt
    time.sleep(2.5)  # a run that had started after all would have finished by now
    assert sorted(p.name for p in tmp_path.glob("*.done")) == []  # no run went on or started
