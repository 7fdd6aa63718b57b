"""docs/results/person_seconds.csv is the time model's seconds for the configs' clips."""

import importlib.util
import sys
from pathlib import Path

import pytest

TOOL = Path(__file__).resolve().parents[1] / "tools" / "person_seconds.py"
spec = importlib.util.spec_from_file_location("person_seconds", TOOL)
person_seconds = importlib.util.module_from_spec(spec)
sys.modules["person_seconds"] = person_seconds
spec.loader.exec_module(person_seconds)


def test_the_committed_table_is_what_the_configs_and_the_model_give():
    table = person_seconds.rows()
    assert person_seconds.OUT.read_text() == person_seconds.render(table)
    pendulum = {r["kind"]: r for r in table
                if r["config"] == "configs/feedback_kinds_pendulum.yaml"}
    # the model by hand: 50 steps of 0.05 s watched 1.14 times per compared segment, 6 s to
    # decide a comparison; 1.02 times per rated one and 4 s; a best of 4: 4 + 2 log2 4 s
    assert pendulum["comparison"]["seconds"] == pytest.approx(2 * 2.5 * 1.14 + 6)
    assert pendulum["rating"]["seconds"] == pytest.approx(2.5 * 1.02 + 4)
    assert pendulum["choice"]["seconds"] == pytest.approx(4 * 2.5 * 1.14 + 4 + 2 * 2)


def test_check_fails_on_a_stale_table(tmp_path, monkeypatch, capsys):
    stale = tmp_path / "person_seconds.csv"
    stale.write_text(person_seconds.OUT.read_text().replace("11.7", "11.8", 1))
    monkeypatch.setattr(person_seconds, "OUT", stale)
    assert person_seconds.main(["--check"]) == 1
    assert "is not what the configs give" in capsys.readouterr().err
