"""Writing a label store: queries, one answer, many answers in one transaction.

Every write is one ``BEGIN IMMEDIATE`` ... ``COMMIT`` transaction on a connection with
``synchronous=FULL`` (:mod:`oracles.labels.store.tables`), so a method returns only once what
it wrote is on disk. Input is checked before the transaction starts; a failed write rolls back
and leaves the store as it was.
"""

from __future__ import annotations

import math
import sqlite3
import time
import unicodedata
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, Literal, NamedTuple

from oracles.errors import (
    AlreadyAnsweredError,
    ConflictingAnswerError,
    DuplicateAnswerError,
    LabelStoreError,
)
from oracles.labels.store.reads import StoreReads
from oracles.queries import ANSWER_TYPES, QUERY_TYPES, Answer, Query, check_answer
from oracles.serialization import canonical_json

__all__ = ["AnswerRow", "EncodedAnswer", "StoreWrites", "check_teacher", "immediate_transaction"]

_IMPORT_CACHE_KIB = 256 * 1024
"""SQLite page cache of a write of many answers [KiB]: 100,000 answers of an import fit (with a
2 MiB cache their pages spill to the WAL and are read back, 40 GB of reads for 100,000)."""

_SAME_ANSWER = "query_id = ? AND teacher = ? AND created = ? AND payload = ?"


class EncodedAnswer(NamedTuple):
    """One checked answer as its table row is written (see ``StoreWrites._append_encoded``)."""

    query_id: str
    """Content id of the query (of ``query_payload``)."""
    kind: str
    """The query's kind."""
    query_payload: str
    """Canonical JSON of the query's payload."""
    teacher: str
    """Id of the teacher that gave it."""
    created: float
    """When it was given, Unix time [s] (finite)."""
    answer_payload: str
    """Canonical JSON of the answer's payload."""


class AnswerRow(NamedTuple):
    """One answer to append with :meth:`LabelStore.record_answers` (e.g. a line of an import)."""

    query: Query
    """The query answered (stored first if new)."""
    answer: Answer
    """The answer; it must fit the query."""
    teacher: str
    """Id of the teacher that gave it."""
    created: float
    """When it was given, Unix time [s] (finite)."""


_REFUSED_CATEGORIES = {
    "Cc": "a control character",
    "Cf": "an invisible formatting character (such as a bidirectional override)",
    "Cs": "a lone surrogate",
    "Zl": "a line separator",
    "Zp": "a paragraph separator",
}


def check_teacher(teacher: object, name: str = "teacher") -> str:
    """Return ``teacher`` if it is a valid teacher id, else raise ValueError naming the problem.

    A teacher id is a non-empty str without control characters (newline, NUL, ...), invisible
    formatting characters (the bidirectional overrides U+202A-U+202E and U+2066-U+2069, zero
    widths), lone surrogates or line/paragraph separators: ids are printed in summaries, logs
    and the page, where such characters forge lines or reverse text.
    """
    if not isinstance(teacher, str) or not teacher:
        raise ValueError(f"{name} must be a non-empty str (the teacher id), got {teacher!r}")
    for i, char in enumerate(teacher):
        what = _REFUSED_CATEGORIES.get(unicodedata.category(char))
        if what is not None:
            raise ValueError(
                f"{name} {teacher[:80]!r} holds {what}, U+{ord(char):04X}, at position {i}; "
                "teacher ids must be printable text"
            )
    return teacher


@contextmanager
def immediate_transaction(conn: sqlite3.Connection) -> Iterator[sqlite3.Connection]:
    """``BEGIN IMMEDIATE`` ... ``COMMIT`` on ``conn`` (autocommit mode); rolled back on any error.

    IMMEDIATE takes the write lock at once, so a check made inside the block (is this query
    answered yet?) still holds when the write commits, across threads and processes.
    """
    conn.execute("BEGIN IMMEDIATE")
    try:
        yield conn
        conn.execute("COMMIT")
    except BaseException:
        if conn.in_transaction:
            conn.execute("ROLLBACK")
        raise


class StoreWrites(StoreReads):
    """The writes of :class:`~oracles.labels.store.LabelStore` (on top of its reads)."""

    # ----------------------------------------------------------------------------- plumbing
    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        """One write transaction; committed (and synced) when the block exits normally."""
        with self._read() as conn, immediate_transaction(conn):
            yield conn

    @staticmethod
    def _check_query(query: Any) -> None:
        if type(query) not in QUERY_TYPES.values():
            raise TypeError(
                f"query must be a Choice, Rating, Comparison or Ranking, "
                f"got {type(query).__name__}"
            )

    def _insert_query(
        self, conn: sqlite3.Connection, query: Query, session: str | None, payload: str
    ) -> str:
        qid = query.query_id
        row = conn.execute("SELECT payload FROM queries WHERE id = ?", (qid,)).fetchone()
        if row is None:
            conn.execute(
                "INSERT INTO queries(id, kind, created, session, payload) VALUES (?, ?, ?, ?, ?)",
                (qid, query.kind, time.time(), session, payload),
            )
        elif row[0] != payload:
            raise LabelStoreError(
                f"label store {self.path} already holds a different query with id {qid} "
                "(a content-id collision or a changed payload encoding)"
            )
        return qid

    # ----------------------------------------------------------------------------- writing
    def add_query(self, query: Query, session: str | None = None) -> str:
        """Store ``query`` (idempotent: storing the same query again changes nothing).

        Args:
            query: a Choice, Rating, Comparison or Ranking.
            session: optional label grouping queries (e.g. a run or participant id); the
                session of the first store wins when the same query is added again.

        Returns:
            The query's content id.

        Raises:
            TypeError: if ``query`` is not a query.
            LabelStoreError: if another query with the same id is stored.
        """
        self._check_query(query)
        if session is not None and not isinstance(session, str):
            raise ValueError(f"session must be a str or None, got {type(session).__name__}")
        payload = canonical_json(query.to_payload())
        with self._write() as conn:
            return self._insert_query(conn, query, session, payload)

    def record_answer(
        self,
        query_or_id: Query | str,
        answer: Answer,
        teacher: str,
        *,
        session: str | None = None,
        exclusive: bool = False,
        created: float | None = None,
    ) -> int:
        """Append ``answer`` and commit it; return only once it is durable.

        Args:
            query_or_id: the query (stored first if new) or the id of a stored query.
            answer: the answer; it is checked against the query (see
                :func:`oracles.queries.check_answer`).
            teacher: non-empty id of the teacher that answered.
            session: session the answer is given in (e.g. the run id), recorded with it, and
                with the query if the query is stored here for the first time.
            exclusive: if True, record only if the query has no answer yet; the check runs in
                the same write transaction, so of several processes answering one query at
                once exactly one succeeds (a labelling page with two labellers).
            created: when the answer was given, Unix time [s]; None for now (imports keep the
                original time).

        Returns:
            The answer's ``seq``.

        Raises:
            ValueError: if ``teacher`` is empty or the answer does not fit the query.
            LabelStoreError: if ``query_or_id`` is an id with no stored query.
            AlreadyAnsweredError: with ``exclusive=True``, if the query already has an answer
                (nothing is written).
        """
        check_teacher(teacher)
        if type(answer) not in ANSWER_TYPES.values():
            raise TypeError(
                "answer must be a ChoiceAnswer, RatingAnswer, ComparisonAnswer or RankingAnswer, "
                f"got {type(answer).__name__}"
            )
        if created is not None and not (
            isinstance(created, (int, float)) and math.isfinite(created)
        ):
            raise ValueError(f"created must be a finite Unix time [s] or None, got {created!r}")
        if isinstance(query_or_id, str):
            query = self.get_query(query_or_id)
            query_payload = None
        else:
            self._check_query(query_or_id)
            query = query_or_id
            query_payload = canonical_json(query.to_payload())
        check_answer(query, answer)
        payload = canonical_json(answer.to_payload())
        with self._write() as conn:
            if query_payload is not None:
                self._insert_query(conn, query, session, query_payload)
            if exclusive:
                row = conn.execute(
                    "SELECT seq, teacher FROM answers WHERE query_id = ? ORDER BY seq LIMIT 1",
                    (query.query_id,),
                ).fetchone()
                if row is not None:
                    raise AlreadyAnsweredError(
                        f"{query.kind} query {query.query_id} was already answered (seq {row[0]} "
                        f"by {row[1]!r}); label store {self.path} is unchanged",
                        query_id=query.query_id, seq=int(row[0]), teacher=str(row[1]),
                    )
            stamp = time.time() if created is None else float(created)
            key = (query.query_id, teacher, stamp, payload)
            if created is None:
                # Two equal answers of one teacher within one clock tick: record both, the
                # second a float step later (the UNIQUE index would refuse an equal row).
                while conn.execute(f"SELECT 1 FROM answers WHERE {_SAME_ANSWER}", key).fetchone():
                    stamp = math.nextafter(stamp, math.inf)
                    key = (query.query_id, teacher, stamp, payload)
            try:
                cur = conn.execute(
                    "INSERT INTO answers(query_id, teacher, created, payload, session) "
                    "VALUES (?, ?, ?, ?, ?)",
                    (*key, session),
                )
            except sqlite3.IntegrityError as exc:
                raise DuplicateAnswerError(
                    f"label store {self.path} already holds this answer of {teacher!r} to "
                    f"{query.kind} query {query.query_id} at created={stamp!r}; nothing written"
                ) from exc
            seq = int(cur.lastrowid)
        return seq

    def record_answers(
        self,
        rows: Iterable[AnswerRow],
        *,
        on_duplicate: Literal["skip", "error"] = "skip",
    ) -> tuple[int, int]:
        """Append many answers in ONE transaction: all of them, or (on any error) none.

        Every row is checked (types, the answer fitting its query, a finite ``created``, a
        printable teacher id, see :func:`check_teacher`) before the transaction starts. A row
        equal to a stored answer (same query, teacher, ``created`` and answer payload) is a
        duplicate; the database's UNIQUE index decides it inside the transaction, so two
        processes importing the same rows at once store them once. A row that gives the same
        query, teacher and ``created`` a DIFFERENT answer (stored before, or earlier in
        ``rows``) is a contradiction: one teacher cannot have given two answers at one instant,
        so :class:`ConflictingAnswerError` is raised and nothing is written; the answer stored
        first stays the one kept.

        Args:
            rows: the answers, in the order they get their ``seq``.
            on_duplicate: "skip" (default) leaves out duplicates (also repeats within
                ``rows``); "error" raises :class:`DuplicateAnswerError` and writes nothing.

        Returns:
            ``(written, skipped)`` counts.

        Raises:
            ValueError: if ``on_duplicate`` is unknown, a teacher id is empty, ``created`` is
                not finite, or an answer does not fit its query (naming the row).
            DuplicateAnswerError: with ``on_duplicate="error"``, naming the first duplicate.
            ConflictingAnswerError: naming the first contradicting row and the answer it
                contradicts.
        """
        if on_duplicate not in ("skip", "error"):
            raise ValueError(f"on_duplicate must be 'skip' or 'error', got {on_duplicate!r}")
        prepared = []
        for i, row in enumerate(rows):
            query, answer, teacher, created = row
            self._check_query(query)
            check_teacher(teacher, f"rows[{i}].teacher")
            if isinstance(created, bool) or not (
                isinstance(created, (int, float)) and math.isfinite(created)
            ):
                raise ValueError(
                    f"rows[{i}].created must be a finite Unix time [s], got {created!r}"
                )
            try:
                check_answer(query, answer)
            except ValueError as exc:
                raise ValueError(f"rows[{i}]: {exc}") from exc
            prepared.append(EncodedAnswer(
                query.query_id, query.kind, canonical_json(query.to_payload()), teacher,
                float(created), canonical_json(answer.to_payload())))
        return self._append_encoded(prepared, on_duplicate=on_duplicate)

    def _append_encoded(
        self, rows: Sequence[EncodedAnswer], *, on_duplicate: Literal["skip", "error"]
    ) -> tuple[int, int]:
        """Write rows checked and encoded by the caller in ONE transaction (see record_answers).

        The caller vouches for every row (:meth:`record_answers` and the JSONL import check
        them first): ``query_id`` is the content id of ``query_payload``, the answer fits the
        query, the teacher id is printable and ``created`` is finite. The queries are inserted
        with ``executemany`` and the answers one statement each (a contradiction or duplicate
        must name its row). A write of many rows gets a page cache of
        :data:`_IMPORT_CACHE_KIB` for its transaction.
        """
        with self._read() as conn:
            cache = int(conn.execute("PRAGMA cache_size").fetchone()[0])
            if len(rows) > 1000:
                conn.execute(f"PRAGMA cache_size = {-_IMPORT_CACHE_KIB}")
        try:
            with self._write() as conn:
                self._insert_queries(conn, rows)
                written = self._insert_answers(conn, rows, on_duplicate)
        finally:
            with self._read() as conn:
                conn.execute(f"PRAGMA cache_size = {cache}")
        return written, len(rows) - written

    def _insert_answers(
        self, conn: sqlite3.Connection, rows: Sequence[EncodedAnswer],
        on_duplicate: Literal["skip", "error"],
    ) -> int:
        """Insert the answers of ``rows`` in order; return how many were new.

        Repeats and contradictions within ``rows`` are found in a dict; the store is asked
        about each row only if it held answers before (an import into a new store is one
        ``executemany``).
        """
        stored_before = conn.execute("SELECT 1 FROM answers LIMIT 1").fetchone() is not None
        first: dict[tuple[str, str, float], tuple[str, int]] = {}
        new: list[tuple[str, str, float, str]] = []
        for i, (qid, kind, _, teacher, created, payload) in enumerate(rows):
            seen = first.setdefault((qid, teacher, created), (payload, i))
            if seen[0] != payload:
                self._conflict(i, f"rows[{seen[1]}]", None, seen[1], kind, qid, teacher,
                               created)
            if seen[1] != i:
                if on_duplicate == "error":
                    self._duplicate(kind, qid, teacher, created)
                continue
            if stored_before:
                other = conn.execute(
                    # the UNIQUE index: left alone, SQLite takes the teacher index and scans
                    # every answer of the teacher for each row (an import of n lines: n**2 / 2)
                    "SELECT seq FROM answers INDEXED BY answers_unique WHERE query_id = ? AND "
                    "teacher = ? AND created = ? ORDER BY seq LIMIT 1",
                    (qid, teacher, created),
                ).fetchone()
                if other is not None:
                    same = conn.execute(
                        "SELECT 1 FROM answers WHERE query_id = ? AND teacher = ? AND "
                        "created = ? AND payload = ?", (qid, teacher, created, payload),
                    ).fetchone()
                    if same is None:
                        self._conflict(i, f"stored answer seq {other[0]}", int(other[0]), None,
                                       kind, qid, teacher, created)
                    if on_duplicate == "error":
                        self._duplicate(kind, qid, teacher, created)
                    continue
            new.append((qid, teacher, created, payload))
        conn.executemany(
            "INSERT INTO answers(query_id, teacher, created, payload) VALUES (?, ?, ?, ?)", new
        )
        return len(new)

    @staticmethod
    def _conflict(i: int, where: str, seq: int | None, earlier: int | None, kind: str,
                  qid: str, teacher: str, created: float) -> None:
        raise ConflictingAnswerError(
            f"rows[{i}] contradicts {where}: two different answers of {teacher!r} "
            f"to {kind} query {qid} at created={created!r}; "
            "nothing was written (the first one stays)",
            index=i, seq=seq, earlier_index=earlier,
        )

    def _duplicate(self, kind: str, qid: str, teacher: str, created: float) -> None:
        raise DuplicateAnswerError(
            f"label store {self.path} already holds the answer of {teacher!r} to "
            f"{kind} query {qid} at created={created!r} "
            "(on_duplicate='error'); nothing was written"
        )

    def _insert_queries(self, conn: sqlite3.Connection, rows: Sequence[EncodedAnswer]) -> None:
        """Insert the rows' new queries (in row order) and refuse a changed stored payload."""
        seen: dict[str, str] = {}
        for r in rows:
            if seen.setdefault(r.query_id, r.query_payload) != r.query_payload:
                self._collision(r.query_id)
        ids = list(seen)
        for start in range(0, len(ids), 500):
            chunk = ids[start:start + 500]
            marks = ", ".join("?" * len(chunk))
            for qid, payload in conn.execute(
                f"SELECT id, payload FROM queries WHERE id IN ({marks})", chunk
            ):
                if payload != seen[qid]:
                    self._collision(qid)
        now = time.time()
        conn.executemany(
            "INSERT INTO queries(id, kind, created, session, payload) VALUES (?, ?, ?, NULL, ?) "
            "ON CONFLICT(id) DO NOTHING",
            ((r.query_id, r.kind, now, r.query_payload) for r in rows),
        )

    def _collision(self, qid: str) -> None:
        raise LabelStoreError(
            f"label store {self.path} already holds a different query with id {qid} "
            "(a content-id collision or a changed payload encoding)"
        )
