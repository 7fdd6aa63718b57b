"""The cup-and-ball raters (anchoring, drift, strategy change) rating segments of any task.

:class:`SegmentStarRater` puts a roll-out rater of :mod:`oracles.simulated.cup_and_ball` (a
:class:`~oracles.simulated.cup_and_ball.HumanStarRater`, an
:class:`~oracles.simulated.cup_and_ball.ObjectiveRater`, anything with ``rate(Rating)`` that
reads ``{"cost", "hit", "rollout"}`` from the context) in front of a learner's segment ratings
(PEBBLE with ``feedback_kind="rating"``). It turns the segment's true mean reward per step
(the learner's ``context[TRUE_REWARDS_KEY]``) into the camera measurement those raters
perceive:

- shortfall s = (high - mean reward) / (high - low), clipped to [0, 1] (0: the best the task
  pays, 1: the worst), over the task's reward range per step ``reward_range = (low, high)``;
- cost = 4 x ``near`` x s [m], so the rater's prior scale [near, 4 near] spans the range and
  "near the cup" (5 stars before the rater's strategy change) is the best quarter;
- hit = s <= ``hit_shortfall`` (the task done, e.g. the pendulum held upright), which is what
  switches a :class:`~oracles.simulated.cup_and_ball.HumanStarRater` to "5 stars only for hits".

The rater's behaviours (perception noise, anchoring on the first roll-outs, drift, strategy
change) then act on segments exactly as on roll-outs; ``rollout`` counts the segments rated.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from oracles.context import TRUE_REWARDS_KEY
from oracles.queries import Rating, RatingAnswer

__all__ = ["SegmentStarRater"]


class SegmentStarRater:
    """A cup-and-ball star rater rating segments by their true reward (see the module docs).

    Args:
        rater: a roll-out rater with ``rate(Rating) -> RatingAnswer`` on stars 1-5.
        reward_range: (lowest, highest) reward per step of the task (Pendulum: (-16.2736, 0)).
        near: the rater's "near the cup" cost [m]; None: ``rater.near`` (a HumanStarRater's),
            else 0.02794 (the paper's cup radius).
        hit_shortfall: shortfall at or below which a segment counts as a hit (0.05).

    Raises:
        ValueError: for a reward range without highest > lowest, or a shortfall outside
            [0, 1].
    """

    uses_true_reward = True
    """The learner must put the segment's true rewards into the query's context."""

    def __init__(self, rater: Any, reward_range: tuple[float, float], *,
                 near: float | None = None, hit_shortfall: float = 0.05) -> None:
        lo, hi = (float(v) for v in reward_range)
        if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
            raise ValueError(f"reward_range must be finite (lowest, highest) with highest > "
                             f"lowest, got {reward_range!r}")
        if not 0 <= hit_shortfall <= 1:
            raise ValueError(f"hit_shortfall must be in [0, 1], got {hit_shortfall}")
        if not callable(getattr(rater, "rate", None)):
            raise TypeError(f"rater must have a rate(Rating) method, got {type(rater).__name__}")
        self.rater = rater
        self.reward_range = (lo, hi)
        self.near = float(near if near is not None else getattr(rater, "near", 0.02794))
        self.hit_shortfall = float(hit_shortfall)
        self.rated = 0
        """Segments rated so far (the ``rollout`` index the rater sees)."""

    @property
    def teacher_id(self) -> str:
        """Id to record with this teacher's answers."""
        return f"segment-{type(self.rater).__name__}"

    def measurement(self, rewards: Sequence[float]) -> dict[str, Any]:
        """The camera measurement ``{"cost" [m], "hit", "rollout"}`` of a segment's rewards."""
        lo, hi = self.reward_range
        shortfall = float(np.clip((hi - float(np.mean(rewards))) / (hi - lo), 0.0, 1.0))
        return {"cost": 4 * self.near * shortfall, "hit": shortfall <= self.hit_shortfall,
                "rollout": self.rated}

    def rate(self, query: Rating) -> RatingAnswer:
        """The wrapped rater's stars for the segment in ``query.rollout``.

        Raises:
            ValueError: if the query's scale is not (1, 5) or its context lacks the rewards.
        """
        if tuple(query.scale) != (1, 5):
            raise ValueError(f"SegmentStarRater rates on stars (1, 5), got scale {query.scale}")
        rewards = query.context.get(TRUE_REWARDS_KEY)
        if isinstance(rewards, Sequence) and len(rewards) == 1 and isinstance(rewards[0],
                                                                               Sequence):
            rewards = rewards[0]
        T = query.rollout.shape[0]
        if not isinstance(rewards, Sequence) or len(rewards) != T:
            raise ValueError(f"SegmentStarRater needs query.context[{TRUE_REWARDS_KEY!r}] = "
                             f"[{T} rewards of the segment], got {type(rewards).__name__}")
        inner = Rating(query.rollout, context=self.measurement(rewards), scale=(1, 5))
        self.rated += 1
        return self.rater.rate(inner)

    def __repr__(self) -> str:
        return (f"SegmentStarRater({self.rater!r}, reward_range={self.reward_range}, "
                f"near={self.near}, hit_shortfall={self.hit_shortfall})")
