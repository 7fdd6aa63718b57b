"""A teacher that answers from a recorded session in a label store."""

from __future__ import annotations

import os
from typing import Literal

from oracles.context import MARGIN_KEY, TRUE_REWARDS_KEY, VECTOR_REWARDS_KEY
from oracles.errors import NoAnswerError
from oracles.labels.store import LabelStore, StoredAnswer, UsesLabelStore
from oracles.protocols import AnswersEveryKind
from oracles.queries import (
    Answer,
    Choice,
    Comparison,
    Query,
    Ranking,
    Rating,
    check_answer,
)

__all__ = ["ReplayTeacher"]

_MATCHES = ("content", "order")
_SIMULATED_KEYS = frozenset({TRUE_REWARDS_KEY, MARGIN_KEY, VECTOR_REWARDS_KEY})
"""Context keys only a simulated teacher's queries carry (:mod:`oracles.context`)."""


class ReplayTeacher(AnswersEveryKind, UsesLabelStore):
    """Answers queries with the answers recorded in a :class:`LabelStore`.

    Implements :class:`~oracles.protocols.ChoiceTeacher`,
    :class:`~oracles.protocols.RatingTeacher` and :class:`~oracles.protocols.ComparisonTeacher`,
    so a learner re-run against a recorded session cannot tell it from the original teacher.

    Two ways to match a query to a recorded answer:

    - ``"content"`` (default): by the query's content id. A query recorded with several answers
      gets them in recorded order each time it is asked again; after the last one it keeps
      getting the last one.
    - ``"order"``: the recorded answers one after another in ``seq`` order, whatever the
      queries' content (for re-runs whose queries differ slightly, e.g. in float noise). The
      next answer must be of the asked query's kind and fit it; otherwise NoAnswerError is
      raised and the answer is not consumed.

    Provenance: :attr:`teacher_id` is the id of the teacher that gave the answer last
    replayed, so a :class:`~oracles.labels.recording.RecordingTeacher` around a replay records
    each answer under its ORIGINAL teacher (``human:alice``), never as "ReplayTeacher".

    Args:
        store_or_path: a :class:`LabelStore`, or the path of an existing one (opened here and
            closed by :meth:`close`).
        teacher: replay only answers recorded by this teacher id; None for all.
        match: "content" or "order", see above.
        source: how errors name where the answers come from; None names the store's path
            (:func:`~oracles.labels.jsonl.replay_from_file` names the labels file, not the
            temporary store it imports it into).

    Raises:
        ValueError: if ``match`` is unknown.
        LabelStoreError: if the path holds no readable label store.
    """

    def __init__(
        self,
        store_or_path: LabelStore | str | os.PathLike[str],
        *,
        teacher: str | None = None,
        match: Literal["content", "order"] = "content",
        source: str | None = None,
    ):
        if match not in _MATCHES:
            raise ValueError(f"match must be one of {_MATCHES}, got {match!r}")
        self._open_store(store_or_path, create=False)  # self.store: where answers come from
        self.teacher = teacher
        """Teacher id whose answers are replayed; None for all."""
        self.match = match
        """How queries are matched to answers: "content" or "order"."""
        self.source = source if source is not None else f"label store {self.store.path}"
        """Where the answers come from, as errors name it."""
        self._last_seq = 0
        self._asked: dict[str, int] = {}
        self._given: set[int] = set()
        self.last_answer: StoredAnswer | None = None
        """The stored answer returned last (its ``teacher`` is the original teacher id)."""

    @property
    def teacher_id(self) -> str:
        """The original teacher id of the answer replayed last.

        Before the first answer: the ``teacher`` filter, else the store's only teacher, else
        ``"replay"`` (a store of several teachers; each answer then names its own).
        """
        if self.last_answer is not None:
            return self.last_answer.teacher
        if self.teacher is not None:
            return self.teacher
        teachers = self.store.teachers()
        return teachers[0] if len(teachers) == 1 else "replay"

    def reset(self) -> None:
        """Start the replay again from the first recorded answer."""
        self._last_seq = 0
        self._asked.clear()
        self._given.clear()
        self.last_answer = None

    @property
    def remaining(self) -> int:
        """How many recorded answers (of :attr:`teacher`, if set) have not been replayed yet.

        It counts down by one with each answer handed out for the first time, in both modes:
        in "order" mode, the answers after the last one replayed; in "content" mode, the
        recorded answers no query has received yet (a query asked again after its last
        recorded answer gets that answer again, which does not count). 0 once every recorded
        answer was given at least once.
        """
        if self.match == "order":
            return len(self.store.answers(teacher=self.teacher, after=self._last_seq))
        return self.store.count(teacher=self.teacher) - len(self._given)

    def _handle(self, query: Query, expected: type) -> Answer:
        if not isinstance(query, expected):
            raise TypeError(
                f"ReplayTeacher.{_method(expected)}() takes a {expected.__name__}, "
                f"got {type(query).__name__}"
            )
        qid = query.query_id
        if self.match == "content":
            recorded = self.store.answers(query_id=qid, teacher=self.teacher)
            if not recorded:
                raise NoAnswerError(self._missing(query, *self._unrecorded(query)))
            i = self._asked.get(qid, 0)
            self._asked[qid] = i + 1
            stored = recorded[min(i, len(recorded) - 1)]
            self._check(query, stored)
            self._given.add(stored.seq)
            self.last_answer = stored
            return stored.answer
        nxt = self.store.answers(teacher=self.teacher, after=self._last_seq, limit=1)
        if not nxt:
            raise NoAnswerError(self._missing(query, "every recorded answer was already replayed"))
        stored = nxt[0]
        if stored.answer.kind != query.kind:
            raise NoAnswerError(
                self._missing(
                    query,
                    f"the next recorded answer (seq {stored.seq}) answers a "
                    f"{stored.answer.kind} query, so the replayed session has diverged",
                )
            )
        self._check(query, stored)
        self._last_seq = stored.seq
        self.last_answer = stored
        return stored.answer

    def _check(self, query: Query, stored: StoredAnswer) -> None:
        try:
            check_answer(query, stored.answer)
        except ValueError as exc:
            raise NoAnswerError(
                self._missing(query, f"the recorded answer seq {stored.seq} does not fit it: {exc}")
            ) from exc

    def _missing(self, query: Query, reason: str, remedy: str = "") -> str:
        n = self.store.count(teacher=self.teacher)
        who = "" if self.teacher is None else f" from teacher {self.teacher!r}"
        return (
            f"ReplayTeacher has no answer for {query.kind} query {query.query_id}: {reason} "
            f"(match={self.match!r}; {self.source} holds {n} answers{who}){remedy}"
        )

    def _unrecorded(self, query: Query) -> tuple[str, str]:
        """Why content matching found nothing, and the two ways out."""
        why = (f"no recorded {query.kind} query has its content id, which covers the query's "
               "arrays and its context, so a re-run must ask bit-identical queries")
        if not _SIMULATED_KEYS & set(query.context):
            answered = self.store.answers(teacher=self.teacher, limit=200)
            for qid in dict.fromkeys(a.query_id for a in answered):
                stored = self.store.get_query(qid)
                keys = sorted(_SIMULATED_KEYS & set(stored.context))
                if stored.kind == query.kind and keys:
                    why = (f"the recorded {query.kind} queries carry a simulated teacher's true "
                           f"rewards in their context ({', '.join(map(repr, keys))}) and this "
                           "one carries none, so their content ids differ: the session was "
                           "recorded with a simulated teacher, and the re-run's learner keeps "
                           "the true rewards from a ReplayTeacher")
                    break
        return why, ("; either re-run the learner with share_true_reward=True (it then puts "
                     "the true rewards into its queries as the recorded run did), or replay "
                     "with match=\"order\" (the recorded answers in order, whatever the "
                     "queries' content)")

    def __repr__(self) -> str:
        return (
            f"ReplayTeacher({str(self.store.path)!r}, teacher={self.teacher!r}, "
            f"match={self.match!r})"
        )


def _method(cls: type) -> str:
    return {Choice: "choose", Rating: "rate", Comparison: "compare", Ranking: "rank"}[cls]
