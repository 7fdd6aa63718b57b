"""Modules that moved into a kind's folder or common/ keep their old import paths (shims, until
0.3), their ``python -m`` entry points, and the names the generic config held."""

import importlib
import subprocess
import sys

import pytest

SHIMS = {
    "validation_study": "option_study.validation",
    "preference_analysis": "option_study.analysis",
    "preference_analysis_tables": "option_study.tables",
    "option_figures": "option_study.figures",
    "cup_teachers": "cup_study.teachers",
    "prefppo_runs": "common.prefppo_runs",
    "feedback_kinds_report": "feedback_kinds.report",
    "reward_learning_config": "reward_learning.config",
    "reward_learning_cells": "reward_learning.cells",
    "reward_learning_report": "reward_learning.report",
    "reward_learning_replication": "reward_learning.replication",
    "segment_pools": "reward_learning.pools",
    "person_time": "common.person_time",
    "people": "common.people",
}


@pytest.mark.parametrize("old", sorted(SHIMS))
def test_a_shim_re_exports_its_modules_names(old):
    shim = importlib.import_module(f"prefenvs.experiments.{old}")
    new = importlib.import_module(f"prefenvs.experiments.{SHIMS[old]}")
    assert shim.__doc__.startswith("Kept for old imports")
    assert shim.__all__
    for name in [*shim.__all__, *getattr(new, "__all__", [])]:
        assert getattr(shim, name) is getattr(new, name), name


@pytest.mark.parametrize("old", ["cup_teachers", "reward_learning_replication"])
def test_the_old_python_m_entry_points_run(old):
    done = subprocess.run([sys.executable, "-m", f"prefenvs.experiments.{old}", "--help"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "usage:" in done.stdout


def test_the_front_models_keep_their_config_path_and_kinds_their_module():
    from prefenvs.experiments import config, registry
    from prefenvs.experiments.common.demos import DemoConfig, OptimizerConfig
    from prefenvs.experiments.front.config import FrontConfig

    assert config.FrontConfig is FrontConfig
    assert (config.DemoConfig, config.OptimizerConfig) == (DemoConfig, OptimizerConfig)
    with pytest.raises(AttributeError, match="no attribute 'Nothing'"):
        config.Nothing  # noqa: B018
    # the registry still imports every module it imported before the folders, in order
    # (kinds added since, as mosaic_rewards, come after them)
    before = [f"prefenvs.experiments.{m}" for m in (
        "front", "cup_study", "option_study", "pebble", "mosaic", "validation_study",
        "preference_analysis", "feedback_kinds", "reward_learning")]
    assert registry.EXPERIMENT_MODULES[:len(before)] == before
    for name, module in [("front", "front"), ("pebble", "pebble"),
                         ("mosaic_ablation", "mosaic"), ("feedback_kinds", "feedback_kinds")]:
        assert registry.experiment_kind(name).runner.__module__.startswith(
            f"prefenvs.experiments.{module}")
