"""Kept for old imports; the module is :mod:`prefenvs.experiments.feedback_kinds.report` now.

``from prefenvs.experiments.feedback_kinds_report import ...`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.feedback_kinds.report``.
"""

from prefenvs.experiments.feedback_kinds.report import *  # noqa: F403
from prefenvs.experiments.feedback_kinds.report import (
    LOOK_FAMILY,
    METRIC_FIELDS,
    TEST_FIELDS,
    ReportConfig,
    feedback_table,
    kind_figure,
    kind_tests,
    ladder_of,
    read_feedback_metrics,
    rung_label,
    sequential_kind_tests,
)
from prefenvs.experiments.stats import (
    versus_cell,
)

__all__ = [
    "feedback_table",
    "kind_figure",
    "kind_tests",
    "ladder_of",
    "LOOK_FAMILY",
    "METRIC_FIELDS",
    "read_feedback_metrics",
    "ReportConfig",
    "rung_label",
    "sequential_kind_tests",
    "TEST_FIELDS",
    "versus_cell",
]
