"""Kept for old imports; the module is :mod:`prefenvs.experiments.option_study.analysis` now.

``from prefenvs.experiments.preference_analysis import ...`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.option_study.analysis``.
"""

from prefenvs.experiments.option_study.analysis import *  # noqa: F403
from prefenvs.experiments.option_study.analysis import (
    AnalysisPopulation,
    PreferenceAnalysisConfig,
    Selections,
    analysis_markdown,
    analyze,
    counterbalanced_orders,
    max_distance_across_users,
    pca_2d,
    plot_selections,
    plot_separability,
    run_preference_analysis,
    selections_from_store,
    separability,
    simulate_selections,
    spread,
)

__all__ = [
    "analysis_markdown",
    "AnalysisPopulation",
    "analyze",
    "counterbalanced_orders",
    "max_distance_across_users",
    "pca_2d",
    "plot_selections",
    "plot_separability",
    "PreferenceAnalysisConfig",
    "run_preference_analysis",
    "Selections",
    "selections_from_store",
    "separability",
    "simulate_selections",
    "spread",
]
