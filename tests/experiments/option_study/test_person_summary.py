"""A person's session summary numbers the executed options as the person saw them (issue 38)."""

import numpy as np

from oracles.simulated.preference_space import PreferenceSpaceUser
from prefenvs.envs.option_selection.env import OptionSelectionEnv
from prefenvs.experiments.option_study import OptionSessionConfig, run_session
from prefenvs.experiments.option_study.sessions import _write_session_summary


def test_records_keep_the_option_number_on_the_screen(small_demo, small_front):
    env = OptionSelectionEnv(small_demo, front_kwargs=small_front, executions=2)
    chosen = []

    class Person:
        def choose(self, query):
            answer = PreferenceSpaceUser([0.2, 0.2, 0.2], seed=0).choose(query)
            chosen.append((query.screen, answer.index))
            return answer

    records = run_session(env, Person(), seed=0)
    refined = [i for screen, i in chosen if screen == "refined"]
    assert [r.option for r in records] == [i + 1 for i in refined]
    assert all(1 <= r.option <= 3 for r in records)


def test_the_summary_shows_the_option_number_and_the_front_point(tmp_path):
    config = OptionSessionConfig.model_validate({"teacher": "terminal", "labeller": "ann"})
    rows = [{"presenter": "paper", "task": "reach", "execution": e + 1, "executed": front,
             "option": option, **{f"estimate_{k}": 0.5 for k in "xyz"}}
            for e, (front, option) in enumerate([(7, 2), (10, 3), (0, 1)])]
    _write_session_summary(config, rows, 6, 1, [], tmp_path / "summary.md")
    text = (tmp_path / "summary.md").read_text()
    for front, option in [(7, 2), (10, 3), (0, 1)]:
        assert f"| option {option} (front point {front}) |" in text
    assert np.all([f"| {front} |" not in text for front in (7, 10, 0)])
