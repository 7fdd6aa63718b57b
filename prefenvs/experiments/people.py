"""Kept for old imports; the module is :mod:`prefenvs.experiments.common.people` now.

``from prefenvs.experiments.people import ...`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.common.people``.
"""

from prefenvs.experiments.common.people import *  # noqa: F403
from prefenvs.experiments.common.people import (
    PersonKind,
    person_teacher,
)

__all__ = [
    "person_teacher",
    "PersonKind",
]
