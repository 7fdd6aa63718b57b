"""The label store's SQLite tables: their layout, creation, version check and migration.

The layout (schema version :data:`SCHEMA_VERSION`) is described in :mod:`oracles.labels.store`.
:func:`prepare` is what :class:`~oracles.labels.store.LabelStore` runs on a fresh connection:
the pragmas (WAL, ``synchronous=FULL``, foreign keys), the tables of a new file, the check of
an existing file's tables and version, and the migration of a version-1 or version-2 store.
(The JSON Schema of a labels-file line is another thing: :mod:`oracles.labels.schema`.)
"""

from __future__ import annotations

import sqlite3
import time
import warnings
from pathlib import Path

from oracles.errors import LabelStoreError

__all__ = ["SCHEMA_VERSION", "prepare"]

SCHEMA_VERSION = 3
"""Version of the table layout this code writes and reads (versions 1 and 2 are migrated)."""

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
    "created REAL NOT NULL, payload TEXT NOT NULL, session TEXT)",
    "CREATE INDEX IF NOT EXISTS answers_by_query ON answers(query_id)",
    "CREATE INDEX IF NOT EXISTS answers_by_teacher ON answers(teacher)",
    "CREATE INDEX IF NOT EXISTS queries_by_kind ON queries(kind)",
    _UNIQUE_ANSWERS,
)


def prepare(conn: sqlite3.Connection, path: Path, *, create: bool, timeout: float) -> None:
    """Set the pragmas, create the tables of an empty database, check them, migrate old ones.

    Called by ``LabelStore.__init__`` only: the warnings' ``stacklevel`` points at its caller.

    Args:
        conn: a fresh connection to ``path`` (autocommit, ``isolation_level=None``).
        path: the database file, named in messages.
        create: create the tables when the database has none; False raises instead.
        timeout: busy timeout [s].

    Raises:
        LabelStoreError: if the database is empty with ``create=False``, or its tables or
            schema version are not a label store's.
        sqlite3.DatabaseError: if the file is not a readable SQLite database.
    """
    conn.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
    mode = _journal_mode_wal(conn, timeout)
    if str(mode).lower() != "wal":
        warnings.warn(
            f"label store {path}: SQLite refused WAL mode (journal_mode={mode}); "
            "answers are still committed before they are returned, but other processes "
            "may block. Put the store on a local file system to fix this.",
            stacklevel=3,
        )
    conn.execute("PRAGMA synchronous = FULL")
    conn.execute("PRAGMA foreign_keys = ON")
    tables = _table_names(conn)
    if not tables:
        if not create:
            raise LabelStoreError(
                f"{path} is an empty database, not a label store (create=False)"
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
        tables = _table_names(conn)
    if _check_schema(conn, path, tables) < SCHEMA_VERSION:
        _migrate(conn, path)


def _journal_mode_wal(conn: sqlite3.Connection, timeout: float) -> str:
    """``PRAGMA journal_mode = WAL``, retried while another connection holds the file.

    Switching a new database to WAL needs the file to itself. When several processes open a
    fresh store at once (a run's workers starting together), SQLite answers some of them
    "database is locked" at once, without waiting for the busy timeout (two connections that
    both hold a read lock and both want the write lock would otherwise deadlock). The switch
    is retried with a growing pause until ``timeout`` seconds have passed; a store already in
    WAL mode answers at once. Returns the journal mode SQLite reports.
    """
    deadline = time.monotonic() + timeout
    pause = 0.005
    while True:
        try:
            return conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        except sqlite3.OperationalError as exc:
            if "locked" not in str(exc) or time.monotonic() + pause > deadline:
                raise
        time.sleep(pause)
        pause = min(2 * pause, 0.25)


def _migrate(conn: sqlite3.Connection, path: Path) -> None:
    """Bring a version-1 or version-2 store to the current version in one transaction.

    Another process may race: the version is read again inside the transaction.

    - 1 -> 2 adds the UNIQUE index over ``(query_id, teacher, created, payload)``. Rows equal
      to an earlier row in all of those (only two imports at once made them) are dropped
      first, keeping the earliest ``seq``; a warning says how many.
    - 2 -> 3 adds ``answers.session``, the session each answer was given in. Before it only
      the query kept a session (the first one that stored it), so every migrated answer gets
      its query's session: right for the session that first asked it, and the only record
      there is. (A version-2 run that answered one query in two sessions recorded one answer:
      the second session reused the first's; see
      :class:`~oracles.labels.recording.RecordingTeacher`.)
    """
    conn.execute("BEGIN IMMEDIATE")
    try:
        row = conn.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        version = int(row[0])  # not migrated meanwhile by another process if still old
        if version == 1:
            dropped = conn.execute(
                "DELETE FROM answers WHERE seq NOT IN (SELECT MIN(seq) FROM answers "
                "GROUP BY query_id, teacher, created, payload)"
            ).rowcount
            conn.execute(_UNIQUE_ANSWERS)
            if dropped:
                warnings.warn(
                    f"label store {path}: migrated from schema version 1, "
                    f"dropping {dropped} answers that exactly repeated an earlier one "
                    "(same query, teacher, time and answer: left by concurrent imports)",
                    stacklevel=4,
                )
        if version in (1, 2):
            columns = {r[1] for r in conn.execute("PRAGMA table_info(answers)").fetchall()}
            if "session" not in columns:
                conn.execute("ALTER TABLE answers ADD COLUMN session TEXT")
            conn.execute(
                "UPDATE answers SET session = "
                "(SELECT q.session FROM queries q WHERE q.id = answers.query_id)"
            )
            conn.execute(
                "UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),)
            )
        conn.execute("COMMIT")
    except BaseException:
        if conn.in_transaction:
            conn.execute("ROLLBACK")
        raise


def _table_names(conn: sqlite3.Connection) -> set[str]:
    rows = conn.execute(
        "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'"
    ).fetchall()
    return {r[0] for r in rows}


def _check_schema(conn: sqlite3.Connection, path: Path, tables: set[str]) -> int:
    """Check the tables and version; return the version (1 and 2 still need migrating)."""
    if "meta" not in tables:
        raise LabelStoreError(
            f"{path} is an SQLite database but not a label store: it lacks the table "
            f"'meta' (it has {sorted(tables)})"
        )
    row = conn.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
    if row is None:
        raise LabelStoreError(
            f"{path} is not a label store: its meta table has no schema_version"
        )
    try:
        version = int(row[0])
    except (TypeError, ValueError):
        raise LabelStoreError(
            f"label store {path} has schema version {row[0]!r}, which this code "
            f"(schema version {SCHEMA_VERSION}) cannot read"
        ) from None
    if version > SCHEMA_VERSION:
        raise LabelStoreError(
            f"label store {path} has schema version {version}, newer than this code's "
            f"schema version {SCHEMA_VERSION}; upgrade prefenvs to read it"
        )
    if version not in (1, 2, SCHEMA_VERSION):
        raise LabelStoreError(
            f"label store {path} has schema version {version}, which this code "
            f"(schema version {SCHEMA_VERSION}) cannot read"
        )
    missing = [t for t in _TABLES if t not in tables]
    if missing:
        raise LabelStoreError(
            f"label store {path} (schema version {version}) lacks the tables {missing}"
        )
    return version
