"""Kept for old imports; the module is :mod:`prefenvs.experiments.reward_learning.cells` now.

``from prefenvs.experiments.reward_learning_cells import ...`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.reward_learning.cells``.
"""

from prefenvs.experiments.reward_learning.cells import *  # noqa: F403
from prefenvs.experiments.reward_learning.cells import (
    FIT_ORDER,
    fit_cell,
    ladder,
    pair_accuracy,
    watch_seconds,
)

__all__ = [
    "fit_cell",
    "FIT_ORDER",
    "ladder",
    "pair_accuracy",
    "watch_seconds",
]
