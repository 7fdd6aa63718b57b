"""Kept for old imports; the module is :mod:`prefenvs.experiments.reward_learning.replication` now.

``from prefenvs.experiments.reward_learning_replication import ...`` and
``python -m prefenvs.experiments.reward_learning_replication`` keep working
through 0.2; the release after next (0.3) removes this module: import from
``prefenvs.experiments.reward_learning.replication``.
"""

from prefenvs.experiments.reward_learning.replication import *  # noqa: F403
from prefenvs.experiments.reward_learning.replication import (
    QUESTIONS,
    REPLICATION_FIELDS,
    main,
    replication,
    replication_lines,
    replication_table,
)
from prefenvs.experiments.reward_learning.replication import _order as _order

__all__ = [
    "main",
    "QUESTIONS",
    "replication",
    "REPLICATION_FIELDS",
    "replication_lines",
    "replication_table",
]


if __name__ == "__main__":
    raise SystemExit(main())
