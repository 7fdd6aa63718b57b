"""Kept for old imports; the module is :mod:`prefenvs.experiments.reward_learning.report` now.

``from prefenvs.experiments.reward_learning_report import ...`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.reward_learning.report``.
"""

from prefenvs.experiments.reward_learning.report import *  # noqa: F403
from prefenvs.experiments.reward_learning.report import (
    FIELDS,
    KINDS,
    METRICS,
    TEST_FIELDS,
    conclusions,
    paired_tests,
    read_metrics,
    reward_figure,
    reward_learning_table,
)
from prefenvs.experiments.stats import (
    holm,
    versus_cell,
)

__all__ = [
    "conclusions",
    "FIELDS",
    "holm",
    "KINDS",
    "METRICS",
    "paired_tests",
    "read_metrics",
    "reward_figure",
    "reward_learning_table",
    "TEST_FIELDS",
    "versus_cell",
]
