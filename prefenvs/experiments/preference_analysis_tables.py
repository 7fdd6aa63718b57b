"""Kept for old imports; the module is :mod:`prefenvs.experiments.option_study.tables` now.

``from prefenvs.experiments.preference_analysis_tables import ...`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.option_study.tables``.
"""

from prefenvs.experiments.option_study.tables import *  # noqa: F403
from prefenvs.experiments.option_study.tables import (
    CUBE_DIAGONAL,
    OBJECTIVES,
    PAPER,
    PAPER_TASKS,
    analysis_tables,
    task_label,
)

__all__ = [
    "analysis_tables",
    "CUBE_DIAGONAL",
    "OBJECTIVES",
    "PAPER",
    "PAPER_TASKS",
    "task_label",
]
