"""Segment feedback of every kind: candidates, queries, answers and the labelled data.

A learner (PEBBLE with ``feedback_kind``) asks each round one kind of query about segments cut
from its replay buffer, through the teacher protocol (:func:`oracles.protocols.ask`):

===========  ======================================  ======================================
kind         query asked                             label kept (:class:`SegmentFeedback`)
===========  ======================================  ======================================
comparison   :class:`~oracles.queries.Comparison`    mu (PEBBLE's own path)
rating       :class:`~oracles.queries.Rating` of     the class, stars - lowest star
             one segment (``rollout``), scale
             (1, n)
choice       :class:`~oracles.queries.Choice` of k   the chosen index
             options, option j's ``trajectory``
             = segment j
ranking      :class:`~oracles.queries.Ranking` of k      the order, best first (a partial
             options (segments), complete, no ties   answer: its first m places)
===========  ======================================  ======================================

The options of a choice or ranking carry no objective vector; their ``objectives`` are a
placeholder ``[0.0]`` (the type requires one) and ``meta["segment"]``
(:data:`oracles.queries.SEGMENT_KEY`) is the segment's index, so the labelling page and the
terminal show them as clips (:func:`oracles.queries.shows_segments`).
For a simulated teacher (``uses_true_reward``) each
query's context holds one reward list per segment shown (:data:`oracles.context.TRUE_REWARDS_KEY`)
and B-Pref's margin.

Query selection (:func:`answer_probs`) scores candidates by the ensemble's distribution over
the kind's answers: P(seg1) for a comparison, RbRL's class probabilities for a rating,
softmax(R) over the k options of a choice, and the Plackett-Luce probability of each of the k!
orders of a ranking; disagreement and entropy (:mod:`agents.common.query_selection`) work on
any such distribution.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.common.buffers import TrueRewardReplayBuffer, sample_segment_pairs
from agents.common.reward_models import (
    FEEDBACK_KINDS,
    RATING_SHARPNESS,
    RewardEnsemble,
    SegmentFeedback,
    rating_probs,
)
from oracles.context import MARGIN_KEY, TRUE_REWARDS_KEY
from oracles.protocols import ask
from oracles.queries import (
    SEGMENT_KEY,
    Choice,
    ChoiceAnswer,
    Option,
    Ranking,
    RankingAnswer,
    Rating,
    RatingAnswer,
)

__all__ = [
    "FEEDBACK_KINDS",
    "MAX_RANKING_K",
    "FeedbackData",
    "SegmentSets",
    "answer_probs",
    "ask_segments",
    "labels_from_answered",
    "sample_segment_sets",
    "segments_per_query",
]

MAX_RANKING_K = 6
"""Largest k of a ranking whose k! orders query selection enumerates (720)."""


def segments_per_query(kind: str, k: int) -> int:
    """Segments a query of ``kind`` shows: 2, 1, or k (choice, ranking).

    Raises:
        ValueError: for an unknown kind or k < 2.
    """
    if kind not in FEEDBACK_KINDS:
        raise ValueError(f"kind must be one of {FEEDBACK_KINDS}, got {kind!r}")
    if k < 2:
        raise ValueError(f"k (segments per choice or ranking) must be >= 2, got {k}")
    return {"comparison": 2, "rating": 1}.get(kind, k)


@dataclass(frozen=True)
class SegmentSets:
    """N candidate queries of S segments each, with the true rewards kept beside them."""

    segments: np.ndarray
    """Shape (N, S, T, D), rows = (flattened observation, action)."""
    true: np.ndarray
    """True per-step rewards, shape (N, S, T)."""

    def __len__(self) -> int:
        return int(self.segments.shape[0])

    def features(self) -> np.ndarray:
        """Each candidate's segments flattened, shape (N, S T D) (k-center)."""
        return self.segments.reshape(len(self), -1)


def sample_segment_sets(buffer: TrueRewardReplayBuffer, n: int, size: int, segment_len: int,
                        rng: np.random.Generator,
                        recent_episodes: int | None = None) -> SegmentSets | None:
    """``n`` candidates of ``size`` independent segments each, every segment within an episode.

    The segments are those of :func:`agents.common.buffers.sample_segment_pairs` (starts
    uniform over the buffer's in-episode windows, all independent), regrouped.

    Args:
        buffer: the learner's buffer.
        n: candidates N >= 1.
        size: segments per candidate S >= 1.
        segment_len: steps T per segment.
        rng: random generator.
        recent_episodes: as for :func:`~agents.common.buffers.sample_segment_pairs`.

    Returns:
        The candidates, or None while the buffer holds no segment of that length.
    """
    if n < 1 or size < 1:
        raise ValueError(f"n and size must be >= 1, got {n} and {size}")
    total = n * size
    pairs = sample_segment_pairs(buffer, -(-total // 2), segment_len, rng, recent_episodes)
    if pairs is None:
        return None
    seg = np.concatenate([pairs.seg0, pairs.seg1])[:total]
    true = np.concatenate([pairs.true0, pairs.true1])[:total]
    return SegmentSets(seg.reshape(n, size, *seg.shape[1:]), true.reshape(n, size, -1))


@dataclass
class FeedbackData:
    """Labelled segments of the kinds other than comparisons, grown one answer at a time."""

    segments: dict[str, np.ndarray] = field(default_factory=dict)
    """Per kind: shape (N, S, T, D)."""
    labels: dict[str, np.ndarray] = field(default_factory=dict)
    """Per kind: rating classes (N,), choices (N,), ranking orders (N, k)."""
    n_ranked: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    """Rankings: how many leading entries of each order the teacher stated, shape (N,)."""

    def __len__(self) -> int:
        return sum(len(v) for v in self.labels.values())

    def count(self, kind: str) -> int:
        """Answers of ``kind`` kept."""
        return len(self.labels.get(kind, ()))

    def add(self, kind: str, segments: np.ndarray, label: Any, n_ranked: int | None = None
            ) -> None:
        """Append one answer: ``segments`` (S, T, D) and its label (class, index or order)."""
        seg = np.asarray(segments, dtype=np.float32)[None]
        lab = np.asarray(label, dtype=np.int64)[None]
        if kind in self.segments:
            if seg.shape[1:] != self.segments[kind].shape[1:]:
                raise ValueError(f"{kind} segments must have shape "
                                 f"{self.segments[kind].shape[1:]}, got {seg.shape[1:]}")
            self.segments[kind] = np.concatenate([self.segments[kind], seg])
            self.labels[kind] = np.concatenate([self.labels[kind], lab])
        else:
            self.segments[kind], self.labels[kind] = seg, lab
        if kind == "ranking":
            m = seg.shape[1] if n_ranked is None else int(n_ranked)
            self.n_ranked = np.append(self.n_ranked, m).astype(np.int64)

    def feedback(self, n_classes: int, sharpness: float = RATING_SHARPNESS
                 ) -> list[SegmentFeedback]:
        """The data as :class:`SegmentFeedback`, one per kind held."""
        out = []
        for kind in FEEDBACK_KINDS:
            if self.count(kind):
                out.append(SegmentFeedback(
                    kind, self.segments[kind], self.labels[kind],
                    n_ranked=self.n_ranked if kind == "ranking" else None,
                    n_classes=n_classes, sharpness=sharpness))
        return out


def _pl_orders(k: int) -> np.ndarray:
    return np.asarray(list(itertools.permutations(range(k))), dtype=np.int64)


def answer_probs(model: RewardEnsemble, kind: str, segments: np.ndarray,
                 data: FeedbackData | None = None, n_classes: int = 5,
                 sharpness: float = RATING_SHARPNESS) -> np.ndarray:
    """Per-member distribution over the answers of each candidate query.

    Args:
        model: the reward ensemble (M members).
        kind: one of :data:`FEEDBACK_KINDS`.
        segments: candidates, shape (N, S, T, D).
        data: the labelled data (a rating's boundaries come from the rated segments).
        n_classes: rating classes.
        sharpness: RbRL's k.

    Returns:
        Shape (M, N, C): C = 2 (seg0, seg1 preferred), n_classes, k (chosen option) or k!
        (orders of :func:`itertools.permutations`, Plackett-Luce probabilities).

    Raises:
        ValueError: for a ranking of more than :data:`MAX_RANKING_K` segments.
    """
    N, S, T, D = segments.shape
    R = model.segment_returns(segments.reshape(N * S, T, D)).reshape(-1, N, S).astype(np.float64)
    if kind == "comparison":
        p = 1.0 / (1.0 + np.exp(-(R[..., 1] - R[..., 0])))
        return np.stack([1 - p, p], axis=-1)
    if kind == "rating":
        if data is not None and data.count("rating"):
            seg = data.segments["rating"]
            lab_r = model.segment_returns(seg[:, 0])
            labels = data.labels["rating"]
        else:
            lab_r, labels = np.zeros((R.shape[0], 0)), np.zeros(0, dtype=np.int64)
        return rating_probs(R[..., 0], lab_r, labels, n_classes, sharpness)
    if kind == "choice":
        e = np.exp(R - R.max(-1, keepdims=True))
        return e / e.sum(-1, keepdims=True)
    if S > MAX_RANKING_K:
        raise ValueError(f"ranking query selection enumerates k! orders; k must be <= "
                         f"{MAX_RANKING_K}, got {S}")
    g = R[..., _pl_orders(S)]  # (M, N, k!, k)
    tail = np.logaddexp.accumulate(g[..., ::-1], axis=-1)[..., ::-1]
    return np.exp((g - tail).sum(-1))


def _options(segments: np.ndarray) -> tuple[Option, ...]:
    return tuple(Option(trajectory=seg, objectives=np.zeros(1), meta={SEGMENT_KEY: j})
                 for j, seg in enumerate(segments))


def ask_segments(teacher: Any, kind: str, segments: np.ndarray, context: dict[str, Any], *,
                 true: np.ndarray | None = None, margin: float = 0.0, n_classes: int = 5
                 ) -> tuple[Any, int | None]:
    """Ask ``teacher`` one query of ``kind`` about ``segments``; returns (label, n_ranked).

    Args:
        teacher: any teacher with ``rate`` (rating), ``choose`` (choice) or ``rank``
            (ranking).
        kind: "rating", "choice" or "ranking".
        segments: the segments shown, shape (S, T, D).
        context: the query's context (provenance); copied, never changed.
        true: their true per-step rewards (S, T) for a simulated teacher, or None (a person).
        margin: B-Pref's margin, given with ``true``.
        n_classes: rating classes (stars 1..n).

    Returns:
        ``(label, n_ranked)``: the class (0 = 1 star), the chosen index or the order from best
        to worst; ``n_ranked`` is the number of ranked places (rankings only, else None).

    Raises:
        ValueError: for kind "comparison" (PEBBLE asks those itself) or an unknown kind.
    """
    def ctx(rows: Sequence[int]) -> dict[str, Any]:
        out = dict(context)
        if true is not None:
            out[TRUE_REWARDS_KEY] = [true[j].tolist() for j in rows]
            out[MARGIN_KEY] = margin
        return out

    if kind == "rating":
        answer = ask(teacher, Rating(segments[0], context=ctx([0]), scale=(1, n_classes)))
        assert isinstance(answer, RatingAnswer)
        return answer.stars - 1, None
    if kind == "choice":
        answer = ask(teacher, Choice(_options(segments), context=ctx(range(len(segments)))))
        assert isinstance(answer, ChoiceAnswer) and answer.index is not None
        return answer.index, None
    if kind != "ranking":
        raise ValueError(f"kind must be 'rating', 'choice' or 'ranking', got {kind!r}")
    query = Ranking(_options(segments), context=ctx(range(len(segments))))
    answer = ask(teacher, query)
    assert isinstance(answer, RankingAnswer)
    return _ranking_label(answer, len(segments))


def _ranking_label(answer: RankingAnswer, k: int) -> tuple[list[int], int]:
    """(full order, places stated) of a ranking answer; tied options in the order given."""
    order = list(answer.order)
    m = k if len(order) >= k - 1 else len(order)  # k - 1 places rank all k
    return order + [j for j in range(k) if j not in order], m


def labels_from_answered(answered: Sequence[tuple[Any, Any]]
                         ) -> list[tuple[str, np.ndarray, Any, int | None]]:
    """Labels of stored rating, choice and ranking answers (a resumed round).

    Args:
        answered: (query, answer) pairs in the order asked.

    Returns:
        ``(kind, segments (S, T, D), label, n_ranked)`` per answer; a partial ranking keeps
        its first m places (a top-m ranking).
    """
    out: list[tuple[str, np.ndarray, Any, int | None]] = []
    for query, answer in answered:
        if isinstance(query, Rating):
            out.append(("rating", np.asarray(query.rollout)[None], answer.stars - query.scale[0],
                        None))
        elif isinstance(query, (Choice, Ranking)):
            segs = np.stack([np.asarray(o.trajectory) for o in query.options])
            if isinstance(query, Choice):
                out.append(("choice", segs, answer.index, None))
            else:
                order, m = _ranking_label(answer, len(segs))
                out.append(("ranking", segs, order, m))
    return out
