"""The one home of experiments: the only place that wires env + learner + teacher + store.

- :mod:`~prefenvs.experiments.registry`: experiment kinds, dispatched on a config's
  ``experiment`` key (``prefenvs run CONFIG``).
- :mod:`~prefenvs.experiments.config`: the strict pydantic base and YAML helpers.
- :mod:`~prefenvs.experiments.runs`: the run-folder scaffolding every runner shares (resolved
  config, process pool with a serial fallback, CSV, ``summary.md``, figure back end).
- :mod:`~prefenvs.experiments.stats`: the statistics of tables and reports.
- One folder per experiment kind, each registering its kinds on import:
  :mod:`~prefenvs.experiments.front`, :mod:`~prefenvs.experiments.option_study`,
  :mod:`~prefenvs.experiments.cup_study`, :mod:`~prefenvs.experiments.pebble`,
  :mod:`~prefenvs.experiments.mosaic`, :mod:`~prefenvs.experiments.feedback_kinds`,
  :mod:`~prefenvs.experiments.reward_learning`; what they share is in
  :mod:`~prefenvs.experiments.common` (a kind never imports another kind).
- :mod:`~prefenvs.experiments.sweep` (conditions x seeds, locally or on Ray) and
  :mod:`~prefenvs.experiments.report` (tables, tests and curves over a sweep).
- :mod:`~prefenvs.experiments.cli`: the ``prefenvs`` console script.

Importing this package imports only the registry; each runner module is imported when its kind
is first used.
"""

from prefenvs.experiments.registry import (
    EXPERIMENT_MODULES,
    ExperimentKind,
    experiment_kind,
    experiment_kinds,
    load_experiment_config,
    register_experiment,
    run_experiment,
)

__all__ = [
    "EXPERIMENT_MODULES",
    "ExperimentKind",
    "experiment_kind",
    "experiment_kinds",
    "load_experiment_config",
    "register_experiment",
    "run_experiment",
]
