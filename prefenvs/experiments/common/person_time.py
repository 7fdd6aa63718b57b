"""The person-time model: modelled seconds per answer of each feedback kind, and measured ones.

A comparison of feedback kinds per person-minute needs what an answer costs a person:
:class:`KindTimes` states the assumptions, :func:`query_seconds` gives one answer's modelled
seconds, :func:`answers_for_minutes` the answers that fill a rung of minutes, and
:func:`measured_seconds` what people took in a label store. Both tiers use it
(``feedback_kinds`` and ``reward_learning``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from prefenvs.experiments.config import StrictModel

__all__ = ["KindTimes", "answers_for_minutes", "measured_seconds", "query_seconds"]


class KindTimes(StrictModel):
    """Seconds a person spends per answer of each kind (assumptions, as the cup-and-ball study's).

    An answer costs watching every segment shown (``T x seconds_per_step``, at least
    ``min_watch`` each, times 1 + the replays per segment) plus deciding. Deciding follows
    the cup-and-ball model (``agents.blackbox.InteractionTimes``: 4 s per star rating, 6 s per
    comparison) and grows with log2 of the options (Hick-Hyman): 4 + 2 log2 k s for the best
    of k (k = 2: the comparison's 6 s), a ranking of k is its k - 1 successive choices
    (sum over j = 2..k of 4 + 2 log2 j), and text adds ``typing`` seconds to a comparison.
    Replays per segment: the study reports 1.02 "replays per roll-out" for ratings and 1.14
    for comparisons; we read them as views with the first showing counted (0.02 and 0.14
    replays; the paper does not say which, its SD .03 around 1.02 fits this reading), and
    choices and rankings take the comparison's.
    """

    rating: float = Field(4.0, ge=0)
    comparison: float = Field(6.0, ge=0)
    typing: float = Field(15.0, ge=0)
    """Seconds to type a sentence of about 12 words (40 words a minute)."""
    replays_rating: float = Field(0.02, ge=0)
    replays_compare: float = Field(0.14, ge=0)
    min_watch: float = Field(1.0, ge=0)
    """Shortest time a person watches one segment [s]."""


def query_seconds(kind: str, k: int, watch: float, times: KindTimes) -> float:
    """Modelled seconds of one answer (:class:`KindTimes`).

    Args:
        kind: one of :data:`KINDS`.
        k: segments per choice or ranking.
        watch: seconds to watch one segment once.
        times: the model.
    """
    slope = times.comparison - times.rating  # per doubling of the options

    def decide(n: int) -> float:
        return times.rating + slope * math.log2(n)

    watch = max(watch, times.min_watch)
    if kind == "rating":
        return watch * (1 + times.replays_rating) + times.rating
    shown = {"comparison": 2, "text": 2}.get(kind, k)
    base = shown * watch * (1 + times.replays_compare)
    if kind in ("comparison", "text"):
        return base + times.comparison + (times.typing if kind == "text" else 0.0)
    if kind == "choice":
        return base + decide(k)
    return base + sum(decide(j) for j in range(2, k + 1))


def answers_for_minutes(kind: str, minutes: float, k: int, watch: float, times: KindTimes
                        ) -> int:
    """Answers of ``kind`` that fill ``minutes`` of modelled person-time (at least 1).

    round(60 m / s), with s the seconds of one answer (:func:`query_seconds`).
    """
    return max(1, round(60.0 * minutes / query_seconds(kind, k, watch, times)))


def measured_seconds(store: str | Path, teacher_prefix: str = "human:") -> dict[str, float]:
    """Median seconds between one person's consecutive answers, per query kind.

    The label store keeps when every answer was committed (the labelling page and the
    terminal record people as ``human:<labeller>``); the gap before an answer is the time the
    person spent on it (watching, replays, deciding). Kinds with fewer than two answers of a
    person are left out.
    """
    from oracles.labels.store import LabelStore

    path = Path(store)
    if not path.is_file():
        return {}
    with LabelStore(path, create=False) as labels:
        answers = [a for a in labels.answers() if a.teacher.startswith(teacher_prefix)]
    gaps: dict[str, list[float]] = {}
    by: dict[str, list[Any]] = {}
    for a in answers:
        by.setdefault(a.teacher, []).append(a)
    for mine in by.values():
        mine.sort(key=lambda a: a.created)
        for prev, cur in zip(mine, mine[1:], strict=False):
            gaps.setdefault(cur.answer.kind, []).append(cur.created - prev.created)
    return {k: float(np.median(v)) for k, v in gaps.items()}
