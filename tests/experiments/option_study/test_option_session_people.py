"""The main job with a person choosing (terminal through a pty, page through its HTTP API),
and the demo user near the front with the summary's regret."""

import csv
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pexpect
import pytest

from oracles import LabelStore
from oracles.human import create_app
from prefenvs.experiments.option_study import (
    OptionSessionConfig,
    UserConfig,
    run_option_sessions,
    session_scores,
)

REPO = Path(__file__).resolve().parents[3]
TINY = {"tasks": [{"source": "synthetic:reach", "n": 50}], "presenters": ["paper"],
        "executions": 1, "front": {"n_evals": 100, "pop_size": 50}}


def test_session_scores_match_a_direct_computation():
    front = np.array([[0.0, 0.0, 1.0], [0.5, 0.5, 0.5], [1.0, 0.0, 0.0]])
    scores = session_scores(front, np.array([0.9, 0.1, 0.1]), np.array([0.4, 0.4, 0.6]))
    assert scores["selected"] == 2 and scores["best"] == 1
    assert scores["regret"] == pytest.approx(np.sqrt(0.25 + 0.25 + 0.25))
    assert scores["error"] == pytest.approx(np.sqrt(0.25 + 0.09 + 0.25))
    # the estimate picks what the user would: no regret although the error is not 0
    assert session_scores(front, np.array([0.6, 0.4, 0.4]),
                          np.array([0.5, 0.5, 0.6]))["regret"] == 0.0
    assert session_scores(front, np.zeros(3), None) == {}


def test_demo_user_lies_near_the_front_and_uniform_stays_a_choice():
    rng = np.random.default_rng(3)
    front = rng.uniform(0, 1, (40, 3))
    near = [UserConfig(seed=s, noise=0.01).make(front).preference for s in range(20)]
    assert max(np.linalg.norm(front - p, axis=1).min() for p in near) < 0.06
    far = [UserConfig(seed=s, kind="uniform").make(front).preference for s in range(20)]
    assert np.median([np.linalg.norm(front - p, axis=1).min() for p in far]) > 0.06
    assert UserConfig(preference=[0.1, 0.2, 0.3]).make(front).preference.tolist() == [
        0.1, 0.2, 0.3]


def test_demo_summary_reports_regret_beside_error(tmp_path):
    out = run_option_sessions(OptionSessionConfig.model_validate(
        {**TINY, "executions": 2}), tmp_path, verbose=0)
    rows = list(csv.DictReader((out / "sessions.csv").open()))
    assert {"error", "regret", "selected", "best"} <= set(rows[0])
    assert all(0 <= float(r["regret"]) <= np.sqrt(3) for r in rows)
    text = (out / "summary.md").read_text()
    assert "| error | regret |" in text and "drawn near front" in text


def test_a_person_at_the_terminal_chooses_the_demo_options(tmp_path):
    config = tmp_path / "one.yaml"
    config.write_text("experiment: option_session\ntasks: [{source: 'synthetic:reach', n: 50}]\n"
                      "presenters: [paper, infogain]\nexecutions: 1\n"
                      "front: {n_evals: 100, pop_size: 50}\n")
    out = tmp_path / "run"
    child = pexpect.spawn(
        sys.executable, ["-m", "prefenvs.experiments.cli", "demo", "--config", str(config),
                         "--out", str(out), "--teacher", "terminal", "--labeller", "ana"],
        cwd=str(REPO), env={**os.environ, "PYTHONPATH": str(REPO)}, encoding="utf-8",
        timeout=120)
    screens = 0
    try:
        while child.expect([r"\(broad screen\)", r"\(refined screen\)", pexpect.EOF]) < 2:
            child.expect("choice> ")
            child.sendline("3" if screens % 2 else "1")
            screens += 1
    finally:
        child.close()
    assert child.exitstatus == 0
    assert screens == 4  # two presenters x (a broad and a refined screen)
    with LabelStore(out / "labels.sqlite", create=False) as store:
        assert [a.answer.index for a in store.answers()] == [0, 2, 0, 2]
        assert store.teachers() == ["human:ana"]
    rows = list(csv.DictReader((out / "sessions.csv").open()))
    assert len(rows) == 2 and "error" not in rows[0]
    text = (out / "summary.md").read_text()
    assert "A person at the terminal (1 labeller id)" in text and "regret" not in text


def test_a_person_at_the_page_chooses_the_demo_options(tmp_path):
    config = OptionSessionConfig.model_validate({**TINY, "teacher": "web"})
    done = {}
    worker = threading.Thread(target=lambda: done.update(
        out=run_option_sessions(config, tmp_path, verbose=0)), daemon=True)
    worker.start()
    path = tmp_path / "labels.sqlite"
    end = time.monotonic() + 120
    while not path.exists() and time.monotonic() < end:
        time.sleep(0.05)
    with LabelStore(path) as store:
        client = create_app(store).test_client()
        client.environ_base["HTTP_X_PREFENVS_TOKEN"] = client.application.config["LABEL_TOKEN"]
        answered = 0
        while worker.is_alive() and time.monotonic() < end:
            qid = client.get("/api/next").get_json()["query_id"]
            if qid is None:
                time.sleep(0.05)
                continue
            body = {"labeller": "dana", "answer": {"kind": "choice", "index": 1}}
            assert client.post(f"/api/answer/{qid}", json=body).status_code == 200
            answered += 1
        worker.join(30)
        assert not worker.is_alive() and answered == 2  # a broad and a refined screen
        assert store.teachers() == ["human:dana"]
    text = (done["out"] / "summary.md").read_text()
    assert "A person at the labelling page (1 labeller id)" in text
