"""Reading a label store: its queries and answers, counts, the integrity check.

:class:`StoreReads` holds the connection's read plumbing (one lock, SQLite errors worded as
:class:`~oracles.errors.LabelStoreError`) and every query of the tables; the writes
(:mod:`oracles.labels.store.writes`) build on it, and
:class:`~oracles.labels.store.LabelStore` opens and closes the connection.
"""

from __future__ import annotations

import json
import sqlite3
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from oracles.errors import LabelStoreError
from oracles.queries import QUERY_TYPES, Answer, Query, answer_from_payload, query_from_payload
from oracles.serialization import replace_lone_surrogates

__all__ = ["ANY_SESSION", "StoredAnswer", "StoreReads"]

_ANSWER_COLUMNS = "SELECT seq, query_id, teacher, created, payload, session FROM answers"


@dataclass(frozen=True)
class StoredAnswer:
    """One row of the answers table."""

    seq: int
    """Position in the store (1, 2, ...; strictly increasing in commit order)."""
    query_id: str
    """Content id of the query answered."""
    teacher: str
    """Id of the teacher that answered (e.g. ``"scripted-oracle"``, ``"human:alice"``)."""
    created: float
    """When the answer was recorded, Unix time [s]."""
    answer: Answer
    """The answer itself."""
    session: str | None = None
    """Session the answer was given in (e.g. the run id); None if it was given without one or
    imported from a labels file (which carries none)."""


class _AnySession:
    """The default of a ``session`` filter: answers of every session, recorded with one or not."""

    def __repr__(self) -> str:
        return "ANY_SESSION"


ANY_SESSION: Any = _AnySession()
"""``session=`` value (the default) that matches answers of every session."""


class StoreReads:
    """The reads of :class:`~oracles.labels.store.LabelStore` (which sets the attributes)."""

    path: Path
    """The database file."""
    _lock: threading.RLock
    _conn: sqlite3.Connection | None

    # ----------------------------------------------------------------------------- plumbing
    @contextmanager
    def _read(self) -> Iterator[sqlite3.Connection]:
        with self._lock:
            if self._conn is None:
                raise LabelStoreError(f"label store {self.path} is closed")
            try:
                yield self._conn
            except (sqlite3.Error, UnicodeDecodeError) as exc:
                raise LabelStoreError(
                    f"label store {self.path}: {type(exc).__name__}: {exc}"
                ) from exc

    def _decode_query(self, qid: str, payload: str) -> Query:
        try:
            return query_from_payload(json.loads(payload))
        except ValueError as exc:  # json.JSONDecodeError is a ValueError
            raise LabelStoreError(
                f"label store {self.path}: query {qid} has a malformed payload: {exc}"
            ) from exc

    def _decode_answer(self, row: tuple[Any, ...]) -> StoredAnswer:
        seq, qid, teacher, created, payload, session = row
        try:
            # a reason typed before lone surrogates were refused reads with U+FFFD in their place
            answer = answer_from_payload(replace_lone_surrogates(json.loads(payload)))
        except ValueError as exc:
            raise LabelStoreError(
                f"label store {self.path}: answer seq {seq} has a malformed payload: {exc}"
            ) from exc
        return StoredAnswer(seq=seq, query_id=qid, teacher=teacher, created=created, answer=answer,
                            session=session)

    # ----------------------------------------------------------------------------- reading
    def has_query(self, query_id: str) -> bool:
        """Whether a query with this content id is stored."""
        with self._read() as conn:
            return (
                conn.execute("SELECT 1 FROM queries WHERE id = ?", (query_id,)).fetchone()
                is not None
            )

    def get_query(self, query_id: str) -> Query:
        """Return the stored query with this content id.

        Raises:
            LabelStoreError: if no such query is stored.
        """
        return self._decode_query(query_id, self._query_column(query_id, "payload"))

    def query_session(self, query_id: str) -> str | None:
        """The session stored with a query (the first one that stored it), or None.

        Raises:
            LabelStoreError: if no such query is stored.
        """
        return self._query_column(query_id, "session")

    def _query_column(self, query_id: str, column: str) -> Any:
        with self._read() as conn:
            row = conn.execute(f"SELECT {column} FROM queries WHERE id = ?",  # noqa: S608
                               (query_id,)).fetchone()
        if row is None:
            raise LabelStoreError(f"label store {self.path} holds no query with id {query_id!r}")
        return row[0]

    def queries(self, kind: str | None = None, session: str | None = None) -> list[Query]:
        """Stored queries in the order they were first stored, optionally filtered.

        Args:
            kind: only queries of this kind ("choice", "rating", "comparison"); None for all.
            session: only queries of this session: stored with it, or answered in it (a query
                stored first by another session keeps that one); None for all.
        """
        sql, params = "SELECT id, payload FROM queries WHERE 1", []
        if kind is not None:
            sql, params = sql + " AND kind = ?", [*params, self._kind(kind)]
        if session is not None:
            sql += (" AND (session = ? OR id IN "
                    "(SELECT query_id FROM answers WHERE session = ?))")
            params = [*params, session, session]
        with self._read() as conn:
            rows = conn.execute(sql + " ORDER BY rowid", params).fetchall()
        return [self._decode_query(qid, payload) for qid, payload in rows]

    def pending(self, kind: str | None = None) -> list[Query]:
        """Stored queries that have no answer yet, in the order they were stored.

        Args:
            kind: only queries of this kind; None for all.
        """
        sql = (
            "SELECT id, payload FROM queries q "
            "WHERE NOT EXISTS (SELECT 1 FROM answers a WHERE a.query_id = q.id)"
        )
        params: list[Any] = []
        if kind is not None:
            sql, params = sql + " AND kind = ?", [self._kind(kind)]
        with self._read() as conn:
            rows = conn.execute(sql + " ORDER BY q.rowid", params).fetchall()
        return [self._decode_query(qid, payload) for qid, payload in rows]

    def answers(
        self,
        query_id: str | None = None,
        teacher: str | None = None,
        *,
        after: int | None = None,
        limit: int | None = None,
        session: str | None = ANY_SESSION,
    ) -> list[StoredAnswer]:
        """Stored answers in commit order (ascending ``seq``), optionally filtered.

        Args:
            query_id: only answers to this query; None for all.
            teacher: only answers from this teacher id; None for all.
            after: only answers with ``seq > after``; None for all.
            limit: at most this many answers (the first ones); None for no limit.
            session: only answers given in this session; None for those given without one;
                :data:`ANY_SESSION` (the default) for all.
        """
        sql, params = self._where(query_id, teacher, session)
        if after is not None:
            sql, params = sql + " AND seq > ?", [*params, int(after)]
        sql += " ORDER BY seq"
        if limit is not None:
            if limit < 0:
                raise ValueError(f"limit must be >= 0 or None, got {limit}")
            sql, params = sql + " LIMIT ?", [*params, int(limit)]
        with self._read() as conn:
            rows = conn.execute(_ANSWER_COLUMNS + sql, params).fetchall()
        return [self._decode_answer(row) for row in rows]

    def latest_answer(self, query_id: str, teacher: str | None = None, *,
                      session: str | None = ANY_SESSION) -> StoredAnswer | None:
        """The last answer recorded for ``query_id``, or None.

        Args:
            query_id: the query's content id.
            teacher: only answers from this teacher id; None for all.
            session: only answers given in this session; None for those given without one;
                :data:`ANY_SESSION` (the default) for all.
        """
        sql, params = self._where(query_id, teacher, session)
        with self._read() as conn:
            row = conn.execute(_ANSWER_COLUMNS + sql + " ORDER BY seq DESC LIMIT 1",
                               params).fetchone()
        return None if row is None else self._decode_answer(row)

    def count(self, query_id: str | None = None, teacher: str | None = None) -> int:
        """Number of stored answers, optionally only to ``query_id`` and/or from ``teacher``."""
        sql, params = self._where(query_id, teacher)
        with self._read() as conn:
            return int(conn.execute("SELECT COUNT(*) FROM answers" + sql, params).fetchone()[0])

    @property
    def n_queries(self) -> int:
        """Number of stored queries (answered or not)."""
        with self._read() as conn:
            return int(conn.execute("SELECT COUNT(*) FROM queries").fetchone()[0])

    def teachers(self) -> list[str]:
        """Distinct teacher ids, in the order of their first answer."""
        with self._read() as conn:
            rows = conn.execute(
                "SELECT teacher FROM answers GROUP BY teacher ORDER BY MIN(seq)"
            ).fetchall()
        return [r[0] for r in rows]

    def check_integrity(self) -> None:
        """Run SQLite's ``PRAGMA integrity_check``.

        Raises:
            LabelStoreError: listing the problems SQLite found.
        """
        with self._read() as conn:
            rows = [r[0] for r in conn.execute("PRAGMA integrity_check").fetchall()]
            fk = conn.execute("PRAGMA foreign_key_check").fetchall()
        if rows != ["ok"] or fk:
            raise LabelStoreError(
                f"label store {self.path} failed its integrity check: {rows}"
                + (f"; foreign-key violations: {fk}" if fk else "")
            )

    def __len__(self) -> int:
        """Number of stored answers."""
        return self.count()

    @staticmethod
    def _where(query_id: str | None, teacher: str | None,
               session: str | None = ANY_SESSION) -> tuple[str, list[Any]]:
        clauses, params = [], []
        if query_id is not None:
            clauses.append("query_id = ?")
            params.append(query_id)
        if teacher is not None:
            # with a query id, "+" keeps SQLite off the teacher index, which (one teacher
            # answering everything) would scan every answer for each query
            clauses.append("teacher = ?" if query_id is None else "+teacher = ?")
            params.append(teacher)
        if session is None:
            clauses.append("session IS NULL")
        elif session is not ANY_SESSION:
            if not isinstance(session, str):
                raise ValueError(
                    f"session must be a str, None or ANY_SESSION, got {type(session).__name__}"
                )
            clauses.append("session = ?")
            params.append(session)
        return " WHERE " + (" AND ".join(clauses) if clauses else "1"), params

    @staticmethod
    def _kind(kind: str) -> str:
        if kind not in QUERY_TYPES:
            raise ValueError(f"kind must be one of {sorted(QUERY_TYPES)} or None, got {kind!r}")
        return kind
