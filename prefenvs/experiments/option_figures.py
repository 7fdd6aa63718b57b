"""Kept for old imports; the module is :mod:`prefenvs.experiments.option_study.figures` now.

``from prefenvs.experiments.option_figures import ...`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.option_study.figures``.
"""

from prefenvs.experiments.option_study.figures import *  # noqa: F403
from prefenvs.experiments.option_study.figures import (
    plot_recovery,
    plot_session,
)

__all__ = [
    "plot_recovery",
    "plot_session",
]
