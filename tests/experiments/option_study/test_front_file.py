"""A front computed once (``prefenvs front``'s front.npz) is used by the env and by sessions.

The independent computation is the front the env and the session compute themselves: with
the same demonstration and optimizer settings, the file must give the same front and the
same session, row for row.
"""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest

from prefenvs.elmap import ParetoFront
from prefenvs.envs.option_selection.env import OptionSelectionEnv
from prefenvs.experiments.common.demos import DemoConfig, OptimizerConfig
from prefenvs.experiments.front import FrontConfig, run_front_experiment
from prefenvs.experiments.option_study import OptionSessionConfig, run_option_sessions

TINY = {"n_evals": 100, "pop_size": 50}
REACH = {"source": "synthetic:reach", "n": 50}


@pytest.fixture(scope="module")
def front_file(tmp_path_factory):
    """The front.npz of a front run on the reaching demonstration (50 points)."""
    out = tmp_path_factory.mktemp("front")
    run_front_experiment(FrontConfig(demo=DemoConfig(**REACH), optimizer=OptimizerConfig(**TINY)),
                         out / "run")
    return out / "run" / "front.npz"


def _sessions(tmp_path, name, tasks):
    config = OptionSessionConfig.model_validate({"tasks": tasks, "executions": 2,
                                                 "front": TINY})
    out = run_option_sessions(config, tmp_path / name, verbose=0)
    return list(csv.DictReader((out / "sessions.csv").open()))


def test_a_session_from_the_file_equals_the_recomputed_one(tmp_path, front_file):
    computed = _sessions(tmp_path, "computed", [REACH])
    from_file = _sessions(tmp_path, "file", [{**REACH, "front": str(front_file)}])
    only_file = _sessions(tmp_path, "only", [{"front": str(front_file)}])
    assert computed and from_file == computed
    strip = [{k: v for k, v in r.items() if k != "task"} for r in computed]
    assert [{k: v for k, v in r.items() if k != "task"} for r in only_file] == strip


def test_the_env_takes_the_file_instead_of_computing(front_file):
    front = ParetoFront.load(front_file)
    computed = OptionSelectionEnv(front.demo, front_kwargs={**TINY, "seed": 0})
    given = OptionSelectionEnv(front=front_file, front_kwargs={"n_evals": 10**9})  # never run
    obs_c, _ = computed.reset(seed=3)
    obs_g, _ = given.reset(seed=3)
    np.testing.assert_array_equal(given.demo, front.demo)
    np.testing.assert_array_equal(given.front.weights, computed.front.weights)
    np.testing.assert_array_equal(obs_g["options"], obs_c["options"])
    # a reset option too: the front brings its demonstration
    other = OptionSelectionEnv(np.c_[np.linspace(0, 1, 30), np.zeros(30), np.zeros(30)],
                               front_kwargs=TINY)
    obs_o, _ = other.reset(seed=3, options={"front": str(front_file)})
    np.testing.assert_array_equal(obs_o["options"], obs_c["options"])


def test_a_front_for_another_demonstration_is_refused(tmp_path, front_file):
    with pytest.raises(ValueError, match=re.escape("does not belong to source synthetic:push")):
        OptionSessionConfig.model_validate(
            {"tasks": [{"source": "synthetic:push", "n": 50, "front": str(front_file)}]})
    with pytest.raises(ValueError, match=re.escape("shape (50, 3), this one has shape (60, 3)")):
        OptionSessionConfig.model_validate(
            {"tasks": [{"source": "synthetic:reach", "n": 60, "front": str(front_file)}]})
    front = ParetoFront.load(front_file)
    with pytest.raises(ValueError, match="built for another demonstration"):
        OptionSelectionEnv(front.demo + 0.01, front=front)


def test_a_broken_front_file_is_refused_naming_it(tmp_path, front_file):
    with np.load(front_file) as data:
        arrays = dict(data)
    arrays["objectives"] = arrays["objectives"].copy()
    arrays["objectives"][0, 1] = np.nan
    nan = tmp_path / "nan.npz"
    np.savez(nan, **arrays)
    with pytest.raises(ValueError, match=re.escape(f"{nan}: not a usable Pareto front: the "
                                                   "front's objectives hold 1 NaN")):
        OptionSelectionEnv(front=nan)
    arrays["objectives"][0, 1] = 0.0
    arrays["objective_names"] = np.array(["sse", "time", "jerk"])
    other = tmp_path / "other.npz"
    np.savez(other, **arrays)
    with pytest.raises(ValueError, match="a front over the objectives"):
        OptionSessionConfig.model_validate({"tasks": [{"front": str(other)}]})
    with pytest.raises(ValueError, match="front must be a ParetoFront"):
        OptionSelectionEnv(front=np.zeros((3, 5)))


def test_the_main_job_computes_and_thins_each_task_s_front_once(tmp_path, monkeypatch):
    """Both presenters choose in the same fronts: computed and thinned once per task."""
    import prefenvs.envs.option_selection.env as env_module

    calls = {"pareto_front": 0, "thin_front": 0}

    def counted(name):
        real = getattr(env_module, name)

        def wrapper(*args, **kwargs):
            calls[name] += 1
            return real(*args, **kwargs)
        return wrapper

    for name in calls:
        monkeypatch.setattr(env_module, name, counted(name))
    rows = _sessions(tmp_path, "twice", [REACH, {"source": "synthetic:push", "n": 50}])
    assert {r["presenter"] for r in rows} == {"paper", "infogain"}
    assert calls == {"pareto_front": 2, "thin_front": 2}
