"""A teacher wrapper that writes every query and answer to a label store."""

from __future__ import annotations

import os
import warnings
from typing import Any, Literal

from oracles.context import uses_true_reward
from oracles.labels.store import LabelStore, UsesLabelStore
from oracles.protocols import AnswersEveryKind, teacher_method
from oracles.queries import (
    Answer,
    Query,
    check_answer,
)

__all__ = ["RecordingTeacher"]

ReuseScope = Literal["session", "store"]
_REUSE_SCOPES = ("session", "store")


class RecordingTeacher(AnswersEveryKind, UsesLabelStore):
    """Wraps a teacher so that every answer is committed to a :class:`LabelStore` first.

    For each query it stores the query (so an unanswered one shows in
    :meth:`LabelStore.pending` if the process dies while the teacher thinks), asks ``inner``,
    checks the answer against the query, records it (committed and synced) and only then
    returns it. It implements :class:`~oracles.protocols.ChoiceTeacher`,
    :class:`~oracles.protocols.RatingTeacher` and :class:`~oracles.protocols.ComparisonTeacher`;
    asking a kind that ``inner`` does not handle raises TypeError before anything is written.

    Args:
        inner: the teacher that really answers.
        store: a :class:`LabelStore`, or a path to open (or create) one; a store opened here is
            closed by :meth:`close`.
        teacher_id: id recorded with each answer; None uses the inner teacher's own
            ``teacher_id`` (a person's ``human:<id>``; a replay's original teacher), read
            after each answer so it may change per answer, or else ``type(inner).__name__``.
        session: session recorded with each answer and new query (e.g. the run id); None
            for none.
        reuse_answers: if True, a query whose answer the store already holds (the same content
            id: a resumed run asking again what it asked before a crash) gets that answer back
            and nothing new is recorded. A person is not asked again; a simulated teacher
            (:func:`oracles.context.uses_true_reward`) is run on it unrecorded, so that its
            random stream advances as it did the first time (a differing answer warns, and the
            stored one is kept: the store is the record).
        reuse_scope: which stored answers ``reuse_answers`` returns. ``"session"`` (default):
            only answers given in this teacher's ``session`` (with ``session=None``, only those
            given without one), so that two runs sharing a store, e.g. two conditions of one
            seed in a run folder, each get their own teacher's answers and stay independent.
            ``"store"``: any answer in the store, whichever session gave it (so a person who
            answered a query in one run is not asked it again in another; the runs are then
            coupled through the shared answers). Before schema version 3 the store had no
            answer sessions and reuse was always ``"store"``: runs of one folder whose
            queries coincided shared the first run's answers.

    Raises:
        ValueError: for an empty ``teacher_id`` or an unknown ``reuse_scope``.
    """

    def __init__(
        self,
        inner: Any,
        store: LabelStore | str | os.PathLike[str],
        teacher_id: str | None = None,
        *,
        session: str | None = None,
        reuse_answers: bool = False,
        reuse_scope: ReuseScope = "session",
    ):
        if reuse_scope not in _REUSE_SCOPES:
            raise ValueError(f"reuse_scope must be one of {_REUSE_SCOPES}, got {reuse_scope!r}")
        if teacher_id is not None and (not isinstance(teacher_id, str) or not teacher_id):
            raise ValueError(f"teacher_id must be a non-empty str or None, got {teacher_id!r}")
        self.inner = inner
        """The wrapped teacher."""
        self._teacher_id = teacher_id
        self.teacher_id  # noqa: B018 - checks the inner teacher's id now, not at the first answer
        self._open_store(store)  # self.store: where queries and answers go
        self.session = session
        """Session recorded with each new query."""
        self.reuse_answers = bool(reuse_answers)
        """Whether an answer already stored for a query is returned instead of asking."""
        self.reuse_scope: ReuseScope = reuse_scope
        """Which stored answers are reused: this session's or the whole store's."""

    @property
    def teacher_id(self) -> str:
        """Id recorded with the next answer: the given one, else the inner teacher's own."""
        if self._teacher_id is not None:
            return self._teacher_id
        own = getattr(self.inner, "teacher_id", None)
        if own is None:
            return type(self.inner).__name__
        if not isinstance(own, str) or not own:
            raise ValueError(
                f"{type(self.inner).__name__}.teacher_id must be a non-empty str, got {own!r}"
            )
        return own

    @property
    def uses_true_reward(self) -> bool:
        """Whether the wrapped teacher is a simulated one that reads true rewards."""
        return uses_true_reward(self.inner)

    def _handle(self, query: Query, expected: type) -> Answer:
        if not isinstance(query, expected):
            raise TypeError(
                f"RecordingTeacher expected a {expected.__name__} query, got {type(query).__name__}"
            )
        method = teacher_method(self.inner, query)
        query_id = self.store.add_query(query, session=self.session)
        stored = self._stored_answer(query_id) if self.reuse_answers else None
        if stored is not None:
            if (uses_true_reward(self.inner)
                    and method(query).to_payload() != stored.answer.to_payload()):
                warnings.warn(
                    f"{type(self.inner).__name__} answered query {query_id} differently from "
                    "its stored answer; the stored one is kept (the resumed run may differ "
                    "from an uninterrupted one from here)", RuntimeWarning, stacklevel=3)
            return stored.answer
        answer = method(query)
        try:
            check_answer(query, answer)
        except ValueError as exc:
            raise ValueError(
                f"{type(self.inner).__name__} gave an invalid answer to {query.kind} query "
                f"{query_id}: {exc}"
            ) from exc
        self.store.record_answer(query, answer, self.teacher_id, session=self.session)
        return answer

    def _stored_answer(self, query_id: str) -> Any:
        if self.reuse_scope == "store":
            return self.store.latest_answer(query_id)
        return self.store.latest_answer(query_id, session=self.session)

    def __repr__(self) -> str:
        return (
            f"RecordingTeacher({self.inner!r}, store={str(self.store.path)!r}, "
            f"teacher_id={self.teacher_id!r})"
        )
