"""Queries shared by the human-teacher tests and their helper processes."""

from __future__ import annotations

import numpy as np

from oracles import Choice, Comparison, Option, Rating


def demonstration(n: int = 40) -> np.ndarray:
    t = np.linspace(0, 1, n)
    return np.column_stack([t, np.sin(np.pi * t), 0.3 * t**2])


def choice(screen: str = "broad", allow_back: bool = False) -> Choice:
    demo = demonstration()
    rng = np.random.default_rng(1 if screen == "broad" else 2)
    options = tuple(
        Option(
            demo + 0.05 * (i + 1) * rng.normal(size=demo.shape).cumsum(axis=0) / 10,
            np.array([0.1 * (i + 1), 0.3 - 0.05 * i, 2.0 + i]),
            preference=np.array([i / 2, 1 - i / 2, 0.5]),
        )
        for i in range(3)
    )
    return Choice(
        options, screen=screen, allow_back=allow_back,
        context={"demonstration": demo.round(6).tolist(), "task": "reaching"},
    )


def rating() -> Rating:
    t = np.linspace(0, 3, 30)[:, None]
    return Rating(np.sin(t * np.arange(1, 6)), context={"batch": 1})


def comparison() -> Comparison:
    rng = np.random.default_rng(3)
    return Comparison(
        rng.normal(size=(25, 4)).cumsum(axis=0),
        rng.normal(size=(25, 4)).cumsum(axis=0),
        features=("speed", "distance"),
        context={"env": "corridor"},
    )


def session() -> list:
    """The learner's queries, in the order it asks them."""
    return [choice("broad"), choice("refined", allow_back=True), rating(), comparison()]


def segments(k: int, steps: int = 20, seed: int = 4) -> list[np.ndarray]:
    """k segments of behaviour, (steps, 3) each (e.g. Pendulum observations)."""
    rng = np.random.default_rng(seed)
    return [rng.normal(size=(steps, 3)).cumsum(axis=0) for _ in range(k)]


def segment_options(k: int) -> tuple[Option, ...]:
    """Options as a reward learner asks them: segments marked by ``meta[SEGMENT_KEY]``."""
    from oracles import SEGMENT_KEY

    return tuple(Option(seg, np.zeros(1), meta={SEGMENT_KEY: j})
                 for j, seg in enumerate(segments(k)))


def segment_queries() -> list:
    """A rating of one segment, a best-of-3 choice and a ranking of 4 segments."""
    from oracles import Ranking

    return [Rating(segments(1, seed=5)[0], scale=(1, 4), context={"kind": "rating"}),
            Choice(segment_options(3), context={"kind": "choice"}),
            Ranking(segment_options(4), complete=True, ties=False, context={"kind": "ranking"})]
