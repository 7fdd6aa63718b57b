"""Which queries the labelling page offers, and how it records an answer: the page's queue.

The page (:mod:`oracles.human.routes`) asks its :class:`PageQueue` for the open queries of the
person asking, for their own answer to a query, and to commit an answer. :class:`StoreQueue`
is today's page on one label store: every labeller sees every open query, and the first answer
to a query wins (409 for the rest). A study (:mod:`oracles.study`) gives each participant a
queue of their own (their stores, their crowd assignments) through the same interface.
"""

from __future__ import annotations

from typing import Any, Protocol

from oracles.labels.store import LabelStore, StoredAnswer
from oracles.queries import Answer, Query

__all__ = ["PageQueue", "StoreQueue"]


class PageQueue(Protocol):
    """What the page offers one person and how it records their answers."""

    def pending(self) -> list[Query]:
        """The open queries this person may answer, the one to show next first."""
        ...

    def answered(self, query_id: str) -> StoredAnswer | None:
        """The answer that closes ``query_id`` for this person (shown instead of the query)."""
        ...

    def record(self, query: Query, answer: Answer, teacher: str) -> int:
        """Commit ``answer`` (durable on return) and return its ``seq``.

        Raises:
            oracles.errors.AlreadyAnsweredError: the query takes no more answers (page: 409).
            oracles.human.guards.Rejected: a refusal with its own status (e.g. 403).
        """
        ...

    def history(self) -> list[StoredAnswer]:
        """The answers the history page lists."""
        ...

    def extra(self) -> dict[str, Any]:
        """Fields added to ``GET /api/next`` (e.g. a study's task and phase); {} for none."""
        ...


class StoreQueue:
    """Today's page on one store: all open queries, oldest first; the first answer wins."""

    def __init__(self, store: LabelStore):
        self.store = store

    def pending(self) -> list[Query]:
        """Every query of the store without an answer, oldest first."""
        return self.store.pending()

    def answered(self, query_id: str) -> StoredAnswer | None:
        """The first answer the query got, or None."""
        stored = self.store.answers(query_id=query_id, limit=1)
        return stored[0] if stored else None

    def record(self, query: Query, answer: Answer, teacher: str) -> int:
        """Record exclusively: of several labellers answering at once exactly one wins.

        The answer is recorded in the session of the run that posted the query (the query's
        stored session), so ``answers(session=...)`` finds a run's answers from the page too.
        """
        session = (self.store.query_session(query.query_id)
                   if self.store.has_query(query.query_id) else None)
        return self.store.record_answer(query, answer, teacher, exclusive=True, session=session)

    def history(self) -> list[StoredAnswer]:
        """Every answer of the store."""
        return self.store.answers()

    def extra(self) -> dict[str, Any]:
        """Nothing beyond the page's own fields."""
        return {}
