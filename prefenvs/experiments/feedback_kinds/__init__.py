"""The ``feedback_kinds`` kind: which kind of feedback teaches a reward fastest.

- :mod:`.config`: tasks, kinds, the ladders;
- :mod:`.runner`: one run per (task, kind, rung, seed) and the run folder;
- :mod:`.report`: metrics, paired tests, the table and the figure.

Person-time (:class:`KindTimes`) lives in :mod:`prefenvs.experiments.common.person_time`.
"""

from __future__ import annotations

from prefenvs.experiments.common.person_time import (
    KindTimes,
    answers_for_minutes,
    measured_seconds,
    query_seconds,
)
from prefenvs.experiments.feedback_kinds.config import (
    KINDS,
    METRICS,
    FeedbackKindsConfig,
    FeedbackTaskConfig,
    Kind,
)
from prefenvs.experiments.feedback_kinds.report import (
    TEST_FIELDS,
    feedback_table,
    kind_tests,
    read_feedback_metrics,
)
from prefenvs.experiments.feedback_kinds.runner import _PAGES as _PAGES
from prefenvs.experiments.feedback_kinds.runner import _people as _people
from prefenvs.experiments.feedback_kinds.runner import _random_return as _random_return
from prefenvs.experiments.feedback_kinds.runner import _runs as _runs
from prefenvs.experiments.feedback_kinds.runner import _train_one as _train_one
from prefenvs.experiments.feedback_kinds.runner import run_feedback_kinds
from prefenvs.experiments.registry import register_experiment

__all__ = [
    "answers_for_minutes",
    "feedback_table",
    "FeedbackKindsConfig",
    "FeedbackTaskConfig",
    "Kind",
    "kind_tests",
    "KINDS",
    "KindTimes",
    "measured_seconds",
    "METRICS",
    "query_seconds",
    "read_feedback_metrics",
    "run_feedback_kinds",
    "TEST_FIELDS",
]


register_experiment(
    "feedback_kinds", FeedbackKindsConfig, run_feedback_kinds,
    "ratings, comparisons, rankings, best-of-k choices and text on the same task and teacher",
    resumable=True, metrics=METRICS,
)
