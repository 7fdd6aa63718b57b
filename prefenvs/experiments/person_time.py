"""Kept for old imports; the module is :mod:`prefenvs.experiments.common.person_time` now.

``from prefenvs.experiments.person_time import ...`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.common.person_time``.
"""

from prefenvs.experiments.common.person_time import *  # noqa: F403
from prefenvs.experiments.common.person_time import (
    KindTimes,
    answers_for_minutes,
    measured_seconds,
    query_seconds,
)

__all__ = [
    "answers_for_minutes",
    "KindTimes",
    "measured_seconds",
    "query_seconds",
]
