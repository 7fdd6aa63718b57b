"""Learners and optimizers: PEBBLE, PrefPPO, MOSAIC, PIBB and random optimization.

Each learner takes any teacher of the right protocol (:mod:`oracles.protocols`) and never
imports the label store, a recording wrapper or a concrete teacher; recording is the caller's
choice (wrap the teacher in :class:`oracles.RecordingTeacher`). The names below are imported
on first use, so ``import agents`` (or the numpy-only :mod:`agents.blackbox`) does not load
torch or stable-baselines3.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_LAZY = {
    "PIBB": "agents.blackbox",
    "RandomOptimization": "agents.blackbox",
    "PEBBLE": "agents.pebble",
    "PrefPPO": "agents.prefppo",
    "MOSAIC": "agents.mosaic",
}

__all__ = ["MOSAIC", "PEBBLE", "PIBB", "PrefPPO", "RandomOptimization"]

if TYPE_CHECKING:
    from agents.blackbox import PIBB, RandomOptimization
    from agents.mosaic import MOSAIC
    from agents.pebble import PEBBLE
    from agents.prefppo import PrefPPO


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'agents' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
