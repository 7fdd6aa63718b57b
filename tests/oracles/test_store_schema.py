"""Damaged stores, the schema 1 -> 2 migration, the UNIQUE index behind idempotent imports."""

import sqlite3

import numpy as np
import pytest

from oracles import SCHEMA_VERSION, LabelStore, Rating, RatingAnswer
from oracles.errors import LabelStoreError
from oracles.labels.store import AnswerRow, DuplicateAnswerError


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


def _as_version_1(path, duplicates: int) -> list[tuple]:
    """Turn a fresh store into a schema-1 store holding ``duplicates`` repeated rows."""
    with LabelStore(path) as store:
        for i in range(3):
            store.record_answer(_rating(i), RatingAnswer(1 + i), "t", created=100.0 + i)
        rows = store._conn.execute("SELECT query_id, teacher, created, payload FROM answers")
        rows = rows.fetchall()
    conn = sqlite3.connect(path)
    conn.execute("DROP INDEX answers_unique")
    conn.execute("UPDATE meta SET value = '1' WHERE key = 'schema_version'")
    for r in rows[:duplicates]:  # what two concurrent schema-1 imports left behind
        conn.execute("INSERT INTO answers(query_id, teacher, created, payload) VALUES (?,?,?,?)", r)
    conn.commit()
    conn.close()
    return rows


def test_a_version_1_store_is_migrated_and_its_exact_duplicates_dropped(tmp_path):
    path = tmp_path / "labels.sqlite"
    rows = _as_version_1(path, duplicates=2)
    with pytest.warns(UserWarning, match="dropping 2 answers that exactly repeated"):
        store = LabelStore(path, create=False)
    with store:
        assert [(a.seq, a.created) for a in store.answers()] == [(1, 100.0), (2, 101.0), (3, 102.0)]
        version = store._conn.execute("SELECT value FROM meta WHERE key='schema_version'")
        assert int(version.fetchone()[0]) == SCHEMA_VERSION == 2
        with pytest.raises(sqlite3.IntegrityError):  # now a database constraint
            store._conn.execute(
                "INSERT INTO answers(query_id, teacher, created, payload) VALUES (?,?,?,?)",
                rows[0],
            )
    LabelStore(path).close()  # opening again: nothing left to migrate, no warning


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
