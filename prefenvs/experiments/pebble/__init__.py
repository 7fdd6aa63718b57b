"""The ``pebble`` kind: PEBBLE (or PrefPPO) with a scripted teacher on a gymnasium task.

:mod:`.runner` holds the config and the runner; the settings it shares with the other learning
kinds are in :mod:`prefenvs.experiments.common.settings` and re-exported here.
"""

from __future__ import annotations

from prefenvs.experiments.common.learning import (
    evaluate_with_success,
    run_logger,
)
from prefenvs.experiments.common.settings import (
    PebbleSettings,
    PpoSettings,
    Precision,
    Preset,
    SacSettings,
    ScriptedTeacherConfig,
    Selector,
)
from prefenvs.experiments.pebble.runner import (
    LEARNER_LABELS,
    PebbleConfig,
    check_pebble_env,
    run_pebble,
)
from prefenvs.experiments.pebble.runner import _make_env as _make_env
from prefenvs.experiments.pebble.runner import _train_one as _train_one
from prefenvs.experiments.pebble.runner import _write_summary as _write_summary
from prefenvs.experiments.registry import register_experiment

__all__ = [
    "check_pebble_env",
    "evaluate_with_success",
    "LEARNER_LABELS",
    "PebbleConfig",
    "PebbleSettings",
    "PpoSettings",
    "Precision",
    "Preset",
    "run_logger",
    "run_pebble",
    "SacSettings",
    "ScriptedTeacherConfig",
    "Selector",
]


register_experiment(
    "pebble", PebbleConfig, run_pebble, "PEBBLE (SAC + learned reward) with a scripted teacher",
    resumable=True, metrics=("feedback", "labeled_feedback", "eval_return", "success_rate"),
)
