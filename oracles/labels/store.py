"""The label store: every query and answer, on SQLite, committed before the learner sees it.

One file per run (``labels.sqlite``) with three tables::

    meta(key TEXT PRIMARY KEY, value TEXT)             -- schema_version, created
    queries(id TEXT PRIMARY KEY, kind TEXT, created REAL, session TEXT, payload TEXT)
    answers(seq INTEGER PRIMARY KEY AUTOINCREMENT, query_id TEXT REFERENCES queries(id),
            teacher TEXT, created REAL, payload TEXT)

``id`` is the query's content id (:attr:`oracles.queries.Choice.query_id`), ``created`` is Unix
time in seconds, ``payload`` is the canonical JSON of ``to_payload()``. Since schema version 2
no two answers agree in ``(query_id, teacher, created, payload)`` (a UNIQUE index): that is what
makes imports idempotent even when two run at once. A version-1 store is migrated when it is
opened (exact duplicate rows, which only concurrent imports made, are dropped, keeping the first).
The database runs in WAL mode with ``synchronous=FULL``: :meth:`LabelStore.record_answer` returns
only after the answer's transaction is committed and synced, so a crash (even SIGKILL or power
loss) loses no answer a caller has seen. Answers are only ever appended (apart from that
migration); ``seq`` orders them. A file that cannot be read as a label store (damaged pages
included) raises :class:`~oracles.errors.LabelStoreError` naming it.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
import threading
import time
import unicodedata
import warnings
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, NamedTuple

from oracles.errors import LabelStoreError
from oracles.queries import (
    ANSWER_TYPES,
    QUERY_TYPES,
    Answer,
    Query,
    answer_from_payload,
    check_answer,
    query_from_payload,
)
from oracles.serialization import canonical_json, replace_lone_surrogates

__all__ = [
    "LabelStore",
    "StoredAnswer",
    "AnswerRow",
    "SCHEMA_VERSION",
    "AlreadyAnsweredError",
    "ConflictingAnswerError",
    "DuplicateAnswerError",
    "check_teacher",
]

SCHEMA_VERSION = 2
"""Version of the table layout this code writes and reads (version 1 stores are migrated)."""

_TABLES = ("meta", "queries", "answers")
_UNIQUE_ANSWERS = (
    "CREATE UNIQUE INDEX IF NOT EXISTS answers_unique "
    "ON answers(query_id, teacher, created, payload)"
)
_SCHEMA = (
    "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
    "CREATE TABLE IF NOT EXISTS queries (id TEXT PRIMARY KEY, kind TEXT NOT NULL, "
    "created REAL NOT NULL, session TEXT, payload TEXT NOT NULL)",
    "CREATE TABLE IF NOT EXISTS answers (seq INTEGER PRIMARY KEY AUTOINCREMENT, "
    "query_id TEXT NOT NULL REFERENCES queries(id), teacher TEXT NOT NULL, "
    "created REAL NOT NULL, payload TEXT NOT NULL)",
    "CREATE INDEX IF NOT EXISTS answers_by_query ON answers(query_id)",
    "CREATE INDEX IF NOT EXISTS answers_by_teacher ON answers(teacher)",
    "CREATE INDEX IF NOT EXISTS queries_by_kind ON queries(kind)",
    _UNIQUE_ANSWERS,
)
_SAME_ANSWER = "query_id = ? AND teacher = ? AND created = ? AND payload = ?"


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


class AlreadyAnsweredError(LabelStoreError):
    """An answer was recorded with ``exclusive=True`` for a query that already has one.

    Attributes ``query_id``, ``seq`` and ``teacher`` name the answer that was there first (so
    a caller can word its own message, e.g. without the store's path).
    """

    def __init__(self, message: str, *, query_id: str = "", seq: int = 0, teacher: str = ""):
        super().__init__(message)
        self.query_id = query_id
        self.seq = seq
        self.teacher = teacher


class DuplicateAnswerError(LabelStoreError):
    """:meth:`LabelStore.record_answers` with ``on_duplicate="error"`` met a stored answer."""


class ConflictingAnswerError(LabelStoreError):
    """Two different answers of one teacher to one query at one ``created``; nothing written.

    Raised by :meth:`LabelStore.record_answers` for the second of them.

    Attributes: ``index`` (the refused row), ``seq`` (the answer it contradicts) and
    ``earlier_index`` (that answer's row in the same call, or None if it was stored before).
    """

    def __init__(self, message: str, *, index: int, seq: int, earlier_index: int | None):
        super().__init__(message)
        self.index = index
        self.seq = seq
        self.earlier_index = earlier_index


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


class LabelStore:
    """Queries and answers in one SQLite file (WAL mode, each answer committed on return).

    One store object holds one connection, guarded by a lock, so it may be shared between the
    threads of one process (e.g. a labelling web server). Other processes may open the same file
    at the same time: WAL lets readers run beside one writer, and a writer waits up to
    ``timeout`` seconds for another writer's transaction before failing.

    Args:
        path: the database file (conventionally ``RUN_DIR/labels.sqlite``).
        create: create the file and tables when missing (default). With False, a missing file
            or an empty database raises :class:`~oracles.errors.LabelStoreError`.
        timeout: busy timeout [s] when another connection holds the write lock; default 30.

    Raises:
        LabelStoreError: if the file is not an SQLite database, lacks the label tables, has a
            schema version other than :data:`SCHEMA_VERSION`, or is missing with
            ``create=False``.

    Example:
        >>> with LabelStore(tmp / "labels.sqlite") as store:  # doctest: +SKIP
        ...     seq = store.record_answer(query, RatingAnswer(4), teacher="rater")
    """

    def __init__(self, path: str | os.PathLike[str], *, create: bool = True, timeout: float = 30.0):
        self.path = Path(path)
        """The database file."""
        self._lock = threading.RLock()
        self._conn: sqlite3.Connection | None = None
        if timeout < 0:
            raise ValueError(f"timeout must be >= 0 seconds, got {timeout}")
        self._check_path(create=create)
        try:
            conn = sqlite3.connect(
                str(self.path), timeout=timeout, isolation_level=None, check_same_thread=False
            )
        except sqlite3.Error as exc:
            raise LabelStoreError(f"cannot open label store {self.path}: {exc}") from exc
        try:
            self._setup(conn, create=create, timeout=timeout)
        except (sqlite3.DatabaseError, UnicodeDecodeError) as exc:
            # UnicodeDecodeError: a damaged page handed SQLite text that is not UTF-8.
            conn.close()
            raise LabelStoreError(
                f"{self.path} is not a label store (damaged, or not a readable SQLite "
                f"database: {type(exc).__name__}: {exc})"
            ) from exc
        except OSError as exc:
            conn.close()
            raise LabelStoreError(f"cannot read label store {self.path}: {exc}") from exc
        except BaseException:
            conn.close()
            raise
        self._conn = conn

    def _check_path(self, *, create: bool) -> None:
        """Refuse a folder, a missing file (``create=False``) or a parent that is a file."""
        check_store_parent(self.path)
        if not create and not self.path.exists():
            raise LabelStoreError(f"no label store at {self.path} (the file does not exist)")
        if create:
            try:  # a run folder may not exist yet
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise LabelStoreError(
                    f"cannot create the folder {self.path.parent} of label store {self.path}: "
                    f"{exc}"
                ) from exc

    # ----------------------------------------------------------------------------- opening
    def _setup(self, conn: sqlite3.Connection, *, create: bool, timeout: float) -> None:
        conn.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
        mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        if str(mode).lower() != "wal":
            warnings.warn(
                f"label store {self.path}: SQLite refused WAL mode (journal_mode={mode}); "
                "answers are still committed before they are returned, but other processes "
                "may block. Put the store on a local file system to fix this.",
                stacklevel=3,
            )
        conn.execute("PRAGMA synchronous = FULL")
        conn.execute("PRAGMA foreign_keys = ON")
        tables = self._tables(conn)
        if not tables:
            if not create:
                raise LabelStoreError(
                    f"{self.path} is an empty database, not a label store (create=False)"
                )
            conn.execute("BEGIN IMMEDIATE")
            try:
                for statement in _SCHEMA:
                    conn.execute(statement)
                conn.execute(
                    "INSERT OR IGNORE INTO meta(key, value) VALUES ('schema_version', ?)",
                    (str(SCHEMA_VERSION),),
                )
                conn.execute(
                    "INSERT OR IGNORE INTO meta(key, value) VALUES ('created', ?)",
                    (repr(time.time()),),
                )
                conn.execute("COMMIT")
            except BaseException:
                if conn.in_transaction:
                    conn.execute("ROLLBACK")
                raise
            tables = self._tables(conn)
        if self._check_schema(conn, tables) < SCHEMA_VERSION:
            self._migrate(conn)

    def _migrate(self, conn: sqlite3.Connection) -> None:
        """Bring a version-1 store to version 2 in one transaction (another process may race).

        Version 2 adds the UNIQUE index over ``(query_id, teacher, created, payload)``. Rows
        equal to an earlier row in all of those (only two imports at once made them) are
        dropped first, keeping the earliest ``seq``; a warning says how many.
        """
        conn.execute("BEGIN IMMEDIATE")
        try:
            row = conn.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
            if int(row[0]) == 1:  # not migrated meanwhile by another process
                dropped = conn.execute(
                    "DELETE FROM answers WHERE seq NOT IN (SELECT MIN(seq) FROM answers "
                    "GROUP BY query_id, teacher, created, payload)"
                ).rowcount
                conn.execute(_UNIQUE_ANSWERS)
                conn.execute(
                    "UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),)
                )
                if dropped:
                    warnings.warn(
                        f"label store {self.path}: migrated to schema version {SCHEMA_VERSION}, "
                        f"dropping {dropped} answers that exactly repeated an earlier one "
                        "(same query, teacher, time and answer: left by concurrent imports)",
                        stacklevel=4,
                    )
            conn.execute("COMMIT")
        except BaseException:
            if conn.in_transaction:
                conn.execute("ROLLBACK")
            raise

    @staticmethod
    def _tables(conn: sqlite3.Connection) -> set[str]:
        rows = conn.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'"
        ).fetchall()
        return {r[0] for r in rows}

    def _check_schema(self, conn: sqlite3.Connection, tables: set[str]) -> int:
        """Check the tables and version; return the version (1 still needs migrating)."""
        if "meta" not in tables:
            raise LabelStoreError(
                f"{self.path} is an SQLite database but not a label store: it lacks the table "
                f"'meta' (it has {sorted(tables)})"
            )
        row = conn.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        if row is None:
            raise LabelStoreError(
                f"{self.path} is not a label store: its meta table has no schema_version"
            )
        try:
            version = int(row[0])
        except (TypeError, ValueError):
            raise LabelStoreError(
                f"label store {self.path} has schema version {row[0]!r}, which this code "
                f"(schema version {SCHEMA_VERSION}) cannot read"
            ) from None
        if version > SCHEMA_VERSION:
            raise LabelStoreError(
                f"label store {self.path} has schema version {version}, newer than this code's "
                f"schema version {SCHEMA_VERSION}; upgrade prefenvs to read it"
            )
        if version not in (1, SCHEMA_VERSION):
            raise LabelStoreError(
                f"label store {self.path} has schema version {version}, which this code "
                f"(schema version {SCHEMA_VERSION}) cannot read"
            )
        missing = [t for t in _TABLES if t not in tables]
        if missing:
            raise LabelStoreError(
                f"label store {self.path} (schema version {version}) lacks the tables {missing}"
            )
        return version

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

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        """One write transaction; committed (and synced) when the block exits normally."""
        with self._read() as conn:
            conn.execute("BEGIN IMMEDIATE")
            try:
                yield conn
                conn.execute("COMMIT")
            except BaseException:
                if conn.in_transaction:
                    conn.execute("ROLLBACK")
                raise

    def _decode_query(self, qid: str, payload: str) -> Query:
        try:
            return query_from_payload(json.loads(payload))
        except ValueError as exc:  # json.JSONDecodeError is a ValueError
            raise LabelStoreError(
                f"label store {self.path}: query {qid} has a malformed payload: {exc}"
            ) from exc

    def _decode_answer(self, row: tuple[Any, ...]) -> StoredAnswer:
        seq, qid, teacher, created, payload = row
        try:
            # a reason typed before lone surrogates were refused reads with U+FFFD in their place
            answer = answer_from_payload(replace_lone_surrogates(json.loads(payload)))
        except ValueError as exc:
            raise LabelStoreError(
                f"label store {self.path}: answer seq {seq} has a malformed payload: {exc}"
            ) from exc
        return StoredAnswer(seq=seq, query_id=qid, teacher=teacher, created=created, answer=answer)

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
            session: session recorded with the query if it is stored here for the first time.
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
                    "INSERT INTO answers(query_id, teacher, created, payload) VALUES (?, ?, ?, ?)",
                    key,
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
            prepared.append((query, canonical_json(query.to_payload()), teacher, float(created),
                             canonical_json(answer.to_payload())))
        written, row_of_seq = 0, {}
        with self._write() as conn:
            for i, (query, query_payload, teacher, created, payload) in enumerate(prepared):
                self._insert_query(conn, query, None, query_payload)
                other = conn.execute(
                    "SELECT seq FROM answers WHERE query_id = ? AND teacher = ? AND created = ? "
                    "AND payload != ? ORDER BY seq LIMIT 1",
                    (query.query_id, teacher, created, payload),
                ).fetchone()
                if other is not None:
                    earlier = row_of_seq.get(int(other[0]))
                    where = (f"rows[{earlier}]" if earlier is not None
                             else f"stored answer seq {other[0]}")
                    raise ConflictingAnswerError(
                        f"rows[{i}] contradicts {where}: two different answers of {teacher!r} "
                        f"to {query.kind} query {query.query_id} at created={created!r}; "
                        "nothing was written (the first one stays)",
                        index=i, seq=int(other[0]), earlier_index=earlier,
                    )
                cur = conn.execute(
                    "INSERT INTO answers(query_id, teacher, created, payload) VALUES (?, ?, ?, ?) "
                    "ON CONFLICT(query_id, teacher, created, payload) DO NOTHING",
                    (query.query_id, teacher, created, payload),
                )
                if cur.rowcount == 1:
                    written += 1
                    row_of_seq[int(cur.lastrowid)] = i
                elif on_duplicate == "error":
                    raise DuplicateAnswerError(
                        f"label store {self.path} already holds the answer of {teacher!r} to "
                        f"{query.kind} query {query.query_id} at created={created!r} "
                        "(on_duplicate='error'); nothing was written"
                    )
        return written, len(prepared) - written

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
        with self._read() as conn:
            row = conn.execute("SELECT payload FROM queries WHERE id = ?", (query_id,)).fetchone()
        if row is None:
            raise LabelStoreError(f"label store {self.path} holds no query with id {query_id!r}")
        return self._decode_query(query_id, row[0])

    def queries(self, kind: str | None = None, session: str | None = None) -> list[Query]:
        """Stored queries in the order they were first stored, optionally filtered.

        Args:
            kind: only queries of this kind ("choice", "rating", "comparison"); None for all.
            session: only queries stored with this session; None for all.
        """
        sql, params = "SELECT id, payload FROM queries WHERE 1", []
        if kind is not None:
            sql, params = sql + " AND kind = ?", [*params, self._kind(kind)]
        if session is not None:
            sql, params = sql + " AND session = ?", [*params, session]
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
    ) -> list[StoredAnswer]:
        """Stored answers in commit order (ascending ``seq``), optionally filtered.

        Args:
            query_id: only answers to this query; None for all.
            teacher: only answers from this teacher id; None for all.
            after: only answers with ``seq > after``; None for all.
            limit: at most this many answers (the first ones); None for no limit.
        """
        sql, params = self._where(query_id, teacher)
        if after is not None:
            sql, params = sql + " AND seq > ?", [*params, int(after)]
        sql += " ORDER BY seq"
        if limit is not None:
            if limit < 0:
                raise ValueError(f"limit must be >= 0 or None, got {limit}")
            sql, params = sql + " LIMIT ?", [*params, int(limit)]
        with self._read() as conn:
            rows = conn.execute(
                "SELECT seq, query_id, teacher, created, payload FROM answers" + sql, params
            ).fetchall()
        return [self._decode_answer(row) for row in rows]

    def latest_answer(self, query_id: str, teacher: str | None = None) -> StoredAnswer | None:
        """The last answer recorded for ``query_id`` (optionally from ``teacher``), or None."""
        sql, params = self._where(query_id, teacher)
        with self._read() as conn:
            row = conn.execute(
                "SELECT seq, query_id, teacher, created, payload FROM answers"
                + sql
                + " ORDER BY seq DESC LIMIT 1",
                params,
            ).fetchone()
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
    def _where(query_id: str | None, teacher: str | None) -> tuple[str, list[Any]]:
        clauses, params = [], []
        if query_id is not None:
            clauses.append("query_id = ?")
            params.append(query_id)
        if teacher is not None:
            clauses.append("teacher = ?")
            params.append(teacher)
        return " WHERE " + (" AND ".join(clauses) if clauses else "1"), params

    @staticmethod
    def _kind(kind: str) -> str:
        if kind not in QUERY_TYPES:
            raise ValueError(f"kind must be one of {sorted(QUERY_TYPES)} or None, got {kind!r}")
        return kind

    # ----------------------------------------------------------------------------- closing
    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._conn is None

    def close(self) -> None:
        """Close the connection (idempotent). Every recorded answer is already committed."""
        with self._lock:
            if self._conn is not None:
                self._conn.close()
                self._conn = None

    def __enter__(self) -> LabelStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._conn is None else "open"
        return f"LabelStore({str(self.path)!r}, {state})"


def check_store_parent(path: Path) -> None:
    """Raise LabelStoreError if ``path`` is a folder or its nearest existing parent is a file."""
    if path.is_dir():
        raise LabelStoreError(f"label store path {path} is a directory, not a file")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise LabelStoreError(
                    f"cannot use label store {path}: its parent {parent} is a file, not a folder"
                )
            break


class UsesLabelStore:
    """Base of teachers that work through a label store given as an object or a path.

    A store passed as a :class:`LabelStore` stays the caller's to close; a path is opened
    here and closed by :meth:`close` (also on leaving a ``with`` block).
    """

    store: LabelStore
    _owns_store: bool

    def _open_store(self, store: LabelStore | str | os.PathLike[str], *, create: bool = True
                    ) -> None:
        self._owns_store = not isinstance(store, LabelStore)
        self.store = store if isinstance(store, LabelStore) else LabelStore(store, create=create)

    def close(self) -> None:
        """Close the store if this object opened it."""
        if self._owns_store:
            self.store.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
