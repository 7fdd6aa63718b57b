"""Damaged stores, migrations from schemas 1 and 2, the UNIQUE index behind idempotent imports."""

import sqlite3

import numpy as np
import pytest

from oracles import SCHEMA_VERSION, LabelStore, Rating, RatingAnswer
from oracles.errors import LabelStoreError
from oracles.labels.store import AnswerRow, DuplicateAnswerError
from oracles.serialization import canonical_json


def _rating(i: int) -> Rating:
    return Rating(np.arange(6.0).reshape(3, 2) + i)


def test_a_damaged_schema_page_is_a_label_store_error_naming_the_file(tmp_path):
    path = tmp_path / "labels.sqlite"
    LabelStore(path).close()
    raw = bytearray(path.read_bytes())
    i = raw.find(b"tablemetameta")  # the sqlite_master row of the meta table, on page 1
    assert i > 0
    raw[i + 5 : i + 9] = b"\xff\xfe\xfd\xfc"  # its name is no longer UTF-8
    path.write_bytes(bytes(raw))
    with pytest.raises(UnicodeDecodeError):  # what sqlite3 itself gives
        sqlite3.connect(path).execute("SELECT name FROM sqlite_master").fetchall()
    with pytest.raises(LabelStoreError, match=rf"{path} is not a label store.*UnicodeDecodeError"):
        LabelStore(path)


def test_a_parent_that_is_a_file_is_a_clear_error(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(LabelStoreError, match="its parent .*file is a file, not a folder"):
        LabelStore(tmp_path / "file" / "x.sqlite")
    with pytest.raises(LabelStoreError, match="is a directory"):
        LabelStore(tmp_path)


_OLD_TABLES = (  # the layout of schema versions 1 and 2, as those versions created it
    "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
    "CREATE TABLE queries (id TEXT PRIMARY KEY, kind TEXT NOT NULL, created REAL NOT NULL, "
    "session TEXT, payload TEXT NOT NULL)",
    "CREATE TABLE answers (seq INTEGER PRIMARY KEY AUTOINCREMENT, query_id TEXT NOT NULL "
    "REFERENCES queries(id), teacher TEXT NOT NULL, created REAL NOT NULL, payload TEXT NOT NULL)",
)


def _old_store(path, version: int, sessions: list, duplicates: int = 0) -> list[tuple]:
    """Write a schema-``version`` store (1 or 2) by hand: one query per session, answered once.

    ``duplicates`` rows repeat earlier ones exactly (what two concurrent schema-1 imports left
    behind; schema 2's UNIQUE index refuses them). Returns the answers' rows.
    """
    with LabelStore(tmp := path.with_suffix(".payloads")) as fresh:  # payloads as the code writes
        for i in range(len(sessions)):
            fresh.add_query(_rating(i))
        queries = fresh._conn.execute("SELECT id, kind, payload FROM queries").fetchall()
    tmp.unlink()
    conn = sqlite3.connect(path)
    for statement in _OLD_TABLES:
        conn.execute(statement)
    if version == 2:
        conn.execute("CREATE UNIQUE INDEX answers_unique "
                     "ON answers(query_id, teacher, created, payload)")
    conn.execute("INSERT INTO meta VALUES ('schema_version', ?)", (str(version),))
    rows = []
    for i, ((qid, kind, payload), session) in enumerate(zip(queries, sessions, strict=True)):
        conn.execute("INSERT INTO queries VALUES (?, ?, ?, ?, ?)", (qid, kind, 50.0, session,
                                                                     payload))
        rows.append((qid, "t", 100.0 + i, canonical_json(RatingAnswer(1 + i).to_payload())))
    for r in rows + rows[:duplicates]:
        conn.execute("INSERT INTO answers(query_id, teacher, created, payload) VALUES (?,?,?,?)", r)
    conn.commit()
    conn.close()
    return rows


def _version(store: LabelStore) -> int:
    return int(store._conn.execute("SELECT value FROM meta WHERE key='schema_version'")
               .fetchone()[0])


def test_a_version_1_store_is_migrated_and_its_exact_duplicates_dropped(tmp_path):
    path = tmp_path / "labels.sqlite"
    rows = _old_store(path, 1, [None, None, None], duplicates=2)
    with pytest.warns(UserWarning, match="dropping 2 answers that exactly repeated"):
        store = LabelStore(path, create=False)
    with store:
        assert [(a.seq, a.created) for a in store.answers()] == [(1, 100.0), (2, 101.0), (3, 102.0)]
        assert [a.answer.stars for a in store.answers()] == [1, 2, 3]
        assert _version(store) == SCHEMA_VERSION == 3
        with pytest.raises(sqlite3.IntegrityError):  # now a database constraint
            store._conn.execute(
                "INSERT INTO answers(query_id, teacher, created, payload) VALUES (?,?,?,?)",
                rows[0],
            )
    LabelStore(path).close()  # opening again: nothing left to migrate, no warning


def test_a_version_2_store_gets_answer_sessions_from_its_queries(tmp_path):
    path = tmp_path / "labels.sqlite"
    rows = _old_store(path, 2, ["run-a", None, "run-b"])
    with LabelStore(path, create=False) as store:
        assert _version(store) == 3
        assert [(a.query_id, a.session) for a in store.answers()] == [
            (rows[0][0], "run-a"), (rows[1][0], None), (rows[2][0], "run-b")]
        assert [a.seq for a in store.answers(session="run-b")] == [3]
        assert [a.seq for a in store.answers(session=None)] == [2]
        store.record_answer(rows[0][0], RatingAnswer(5), "t", session="run-b")
        assert [a.answer.stars for a in store.answers(session="run-b")] == [3, 5]
    with LabelStore(path) as again:  # migrated once: the new answer keeps its own session
        assert [a.session for a in again.answers()] == ["run-a", None, "run-b", "run-b"]


def test_a_migration_that_fails_leaves_the_version_2_store_as_it_was(tmp_path):
    import oracles.labels.store.tables as tables

    path = tmp_path / "labels.sqlite"
    _old_store(path, 2, ["run-a"])
    real_execute = sqlite3.Connection.execute

    class Boom(sqlite3.Connection):
        def execute(self, sql, *args):
            if sql.startswith("UPDATE meta"):
                raise sqlite3.OperationalError("disk I/O error (simulated)")
            return real_execute(self, sql, *args)

    conn = sqlite3.connect(path, factory=Boom, isolation_level=None)
    with pytest.raises(sqlite3.OperationalError, match="simulated"):
        tables._migrate(conn, path)
    conn.close()
    conn = sqlite3.connect(path)
    assert [r[1] for r in conn.execute("PRAGMA table_info(answers)")] == [
        "seq", "query_id", "teacher", "created", "payload"]  # the ALTER was rolled back
    assert conn.execute("SELECT value FROM meta").fetchone()[0] == "2"
    conn.close()
    with LabelStore(path) as store:  # the next open migrates it
        assert [a.session for a in store.answers()] == ["run-a"]


def test_record_answers_is_one_transaction_and_skips_or_refuses_duplicates(tmp_path):
    with LabelStore(tmp_path / "l.sqlite") as store:
        rows = [AnswerRow(_rating(i), RatingAnswer(2), "t", 10.0 + i) for i in range(4)]
        assert store.record_answers(rows[:2]) == (2, 0)
        assert store.record_answers(rows + rows[:1]) == (2, 3)  # repeats within and before
        assert len(store) == 4
        with pytest.raises(DuplicateAnswerError, match="on_duplicate='error'"):
            store.record_answers([AnswerRow(_rating(9), RatingAnswer(1), "t", 1.0), rows[0]],
                                 on_duplicate="error")
        assert len(store) == 4 and not store.has_query(_rating(9).query_id)  # rolled back
        bad = AnswerRow(_rating(8), RatingAnswer(2), "t", float("nan"))
        with pytest.raises(ValueError, match=r"rows\[1\].created must be a finite"):
            store.record_answers([AnswerRow(_rating(7), RatingAnswer(2), "t", 1.0), bad])
        assert len(store) == 4 and not store.has_query(_rating(7).query_id)


def test_the_same_answer_twice_in_one_clock_tick_is_still_recorded_twice(tmp_path, monkeypatch):
    import oracles.labels.store.writes as store_module  # stamps the answers

    monkeypatch.setattr(store_module.time, "time", lambda: 1000.0)  # a coarse clock
    with LabelStore(tmp_path / "l.sqlite") as store:
        q = _rating(0)
        store.record_answer(q, RatingAnswer(3), "t")
        store.record_answer(q, RatingAnswer(3), "t")
        created = [a.created for a in store.answers()]
    assert created[0] == 1000.0 and created[1] == np.nextafter(1000.0, np.inf)


class _LockedConnection:
    """A connection whose journal-mode switch is refused ``refusals`` times, as SQLite refuses
    it while other processes open the same new file."""

    def __init__(self, refusals: int):
        self.refusals, self.calls = refusals, 0

    def execute(self, sql: str):
        assert sql == "PRAGMA journal_mode = WAL"
        self.calls += 1
        if self.calls <= self.refusals:
            raise sqlite3.OperationalError("database is locked")
        return sqlite3.connect(":memory:").execute("SELECT 'wal'")


def test_the_switch_to_wal_is_retried_while_another_opener_holds_the_new_file():
    from oracles.labels.store.tables import _journal_mode_wal

    conn = _LockedConnection(refusals=3)
    assert _journal_mode_wal(conn, timeout=5.0) == "wal" and conn.calls == 4


def test_a_store_locked_past_its_timeout_is_an_error_that_says_locked(tmp_path, monkeypatch):
    from oracles.labels.store import tables

    with pytest.raises(sqlite3.OperationalError, match="locked"):  # the retries end
        tables._journal_mode_wal(_LockedConnection(refusals=10**6), timeout=0.05)

    def always_locked(conn, timeout):
        raise sqlite3.OperationalError("database is locked")

    monkeypatch.setattr(tables, "_journal_mode_wal", always_locked)
    with pytest.raises(LabelStoreError, match="stayed locked by another connection"):
        LabelStore(tmp_path / "labels.sqlite", timeout=0.05)
