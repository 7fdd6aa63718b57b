"""Kept for old imports; the module is :mod:`prefenvs.experiments.cup_study.teachers` now.

``from prefenvs.experiments.cup_teachers import ...`` and
``python -m prefenvs.experiments.cup_teachers`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.cup_study.teachers``.
"""

from prefenvs.experiments.cup_study.teachers import *  # noqa: F403
from prefenvs.experiments.cup_study.teachers import (
    COLUMNS,
    comparison_agreement,
    main,
    rating_agreement,
    teacher_agreement,
)

__all__ = [
    "COLUMNS",
    "comparison_agreement",
    "main",
    "rating_agreement",
    "teacher_agreement",
]


if __name__ == "__main__":
    import sys

    sys.exit(main())
