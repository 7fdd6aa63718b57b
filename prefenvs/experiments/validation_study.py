"""Kept for old imports; the module is :mod:`prefenvs.experiments.option_study.validation` now.

``from prefenvs.experiments.validation_study import ...`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.option_study.validation``.
"""

from prefenvs.experiments.option_study.validation import *  # noqa: F403
from prefenvs.experiments.option_study.validation import (
    ROLE_LABELS,
    ROLES,
    STUDY,
    PopulationConfig,
    ValidationStudyConfig,
    plot_ranks,
    rank_statistics,
    ranks_by_role,
    recorded_ranks,
    run_validation_study,
    validation_markdown,
    validation_options,
    validation_query,
)

__all__ = [
    "plot_ranks",
    "PopulationConfig",
    "rank_statistics",
    "ranks_by_role",
    "recorded_ranks",
    "ROLE_LABELS",
    "ROLES",
    "run_validation_study",
    "STUDY",
    "validation_markdown",
    "validation_options",
    "validation_query",
    "ValidationStudyConfig",
]
