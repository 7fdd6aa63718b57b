import importlib.util
import os
import queue
import re
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from oracles import (
    SCHEMA_VERSION,
    Choice,
    ChoiceAnswer,
    Comparison,
    ComparisonAnswer,
    Highlight,
    LabelStore,
    Option,
    Rating,
    RatingAnswer,
    StoredAnswer,
)
from oracles.errors import LabelStoreError, PrefenvsError
from oracles.serialization import canonical_json

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]


def _pairs():
    rng = np.random.default_rng(0)
    opt = Option(
        rng.normal(size=(5, 2)),
        rng.random(3),
        preference=rng.random(3),
        weights=rng.random(5),
        meta={"i": 1},
    )
    x = rng.normal(size=(6, 3))
    x[0, 0] = -0.0
    return [
        (
            Choice((opt, Option(rng.normal(size=(5, 2)), rng.random(3))), allow_back=True),
            ChoiceAnswer(1),
        ),
        (Choice((opt,), screen="refined", allow_back=True), ChoiceAnswer(None, back=True)),
        (Rating(x, context={"video": "a.mp4"}), RatingAnswer(3)),
        (Rating(rng.integers(0, 9, size=(2, 2)), scale=(-2, 2)), RatingAnswer(-2)),
        (
            Comparison(rng.normal(size=(4, 2)), x[:4, :2], features=("f", "g")),
            ComparisonAnswer(
                1.0,
                text="second",
                per_objective=(None, 0.5),
                highlights=(Highlight("g", 1, 1, 4, False),),
            ),
        ),
        (Comparison(x, x + 1), ComparisonAnswer(None)),
    ]


def test_round_trip_every_type(tmp_path):
    path = tmp_path / "labels.sqlite"
    pairs = _pairs()
    with LabelStore(path) as store:
        seqs = [store.record_answer(q, a, teacher=f"t{i % 2}") for i, (q, a) in enumerate(pairs)]
    assert seqs == list(range(1, len(pairs) + 1))
    with LabelStore(path, create=False) as store:
        assert len(store) == len(pairs) and store.n_queries == len(pairs)
        stored = store.answers()
        for (query, answer), row, seq in zip(pairs, stored, seqs, strict=True):
            assert isinstance(row, StoredAnswer)
            assert row.seq == seq and row.query_id == query.query_id
            assert row.answer == answer and type(row.answer) is type(answer)
            assert abs(row.created - time.time()) < 60
            back = store.get_query(query.query_id)
            assert back == query
            assert canonical_json(back.to_payload()) == canonical_json(query.to_payload())
        x = pairs[2][0].rollout
        assert store.get_query(pairs[2][0].query_id).rollout.tobytes() == x.tobytes()
        assert [r.seq for r in store.answers(teacher="t1")] == [2, 4, 6]
        assert store.teachers() == ["t0", "t1"]


def test_pragmas_and_tables(store):
    conn = sqlite3.connect(store.path)
    try:
        assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        assert {"meta", "queries", "answers"} <= tables
        cols = [r[1] for r in conn.execute("PRAGMA table_info(answers)")]
        assert cols == ["seq", "query_id", "teacher", "created", "payload", "session"]
        cols = [r[1] for r in conn.execute("PRAGMA table_info(queries)")]
        assert cols == ["id", "kind", "created", "session", "payload"]
        version = conn.execute("SELECT value FROM meta WHERE key='schema_version'").fetchone()
        assert int(version[0]) == SCHEMA_VERSION == 3
    finally:
        conn.close()
    assert store._conn.execute("PRAGMA synchronous").fetchone()[0] == 2  # FULL
    assert store._conn.execute("PRAGMA foreign_keys").fetchone()[0] == 1


def test_add_query_is_idempotent_and_pending(store):
    pairs = _pairs()
    ids = [store.add_query(q, session="s1") for q, _ in pairs]
    assert ids == [q.query_id for q, _ in pairs]
    assert store.add_query(pairs[0][0], session="other") == ids[0]
    assert store.n_queries == len(pairs) and len(store) == 0
    assert store.pending() == [q for q, _ in pairs]
    store.record_answer(ids[0], pairs[0][1], "t")
    store.record_answer(pairs[3][0], pairs[3][1], "t")
    assert store.pending() == [q for i, (q, _) in enumerate(pairs) if i not in (0, 3)]
    assert store.pending("rating") == [pairs[2][0]]
    assert store.pending(kind="choice") == [pairs[1][0]]
    assert store.queries(kind="comparison") == [pairs[4][0], pairs[5][0]]
    assert store.queries(session="s1") == [q for q, _ in pairs]
    with pytest.raises(ValueError, match=re.escape("kind must be one of")):
        store.pending("poll")


def test_latest_answer_and_filters(store):
    query, _ = _pairs()[2]
    assert store.latest_answer(query.query_id) is None
    store.record_answer(query, RatingAnswer(1), "a")
    store.record_answer(query, RatingAnswer(5), "b")
    store.record_answer(query, RatingAnswer(2), "a")
    assert store.latest_answer(query.query_id).answer == RatingAnswer(2)
    assert store.latest_answer(query.query_id, teacher="b").answer == RatingAnswer(5)
    assert store.count(query_id=query.query_id, teacher="a") == 2
    assert [r.seq for r in store.answers(after=1, limit=1)] == [2]
    assert store.n_queries == 1


def test_record_answer_validates_and_writes_nothing_on_error(store):
    choice, _ = _pairs()[0]
    with pytest.raises(ValueError, match=re.escape("ChoiceAnswer.index must be in [0, 1]")):
        store.record_answer(choice, ChoiceAnswer(2), "t")
    with pytest.raises(ValueError, match=re.escape("must be a ChoiceAnswer, got RatingAnswer")):
        store.record_answer(choice, RatingAnswer(2), "t")
    with pytest.raises(ValueError, match=re.escape("teacher must be a non-empty str")):
        store.record_answer(choice, ChoiceAnswer(0), "")
    assert len(store) == 0 and store.n_queries == 0
    with pytest.raises(LabelStoreError, match=re.escape("holds no query with id 'deadbeef'")):
        store.record_answer("deadbeef", ChoiceAnswer(0), "t")
    with pytest.raises(TypeError,
                       match=re.escape("query must be a Choice, Rating, Comparison or Ranking")):
        store.add_query({"kind": "choice"})


def test_schema_version_mismatch(tmp_path):
    path = tmp_path / "labels.sqlite"
    LabelStore(path).close()
    conn = sqlite3.connect(path)
    conn.execute("UPDATE meta SET value = '7' WHERE key = 'schema_version'")
    conn.commit()
    conn.close()
    msg = f"label store {path} has schema version 7, newer than this code's schema version 3"
    with pytest.raises(LabelStoreError, match=re.escape(msg)):
        LabelStore(path)
    conn = sqlite3.connect(path)
    conn.execute("UPDATE meta SET value = 'banana' WHERE key = 'schema_version'")
    conn.commit()
    conn.close()
    with pytest.raises(LabelStoreError, match=re.escape("schema version 'banana', which this")):
        LabelStore(path)


def test_not_a_database(tmp_path):
    path = tmp_path / "labels.sqlite"
    path.write_bytes(b"this is not sqlite at all, just text " * 100)
    with pytest.raises(LabelStoreError, match=re.escape(f"{path} is not a label store")):
        LabelStore(path)
    assert path.read_bytes().startswith(b"this is not sqlite")  # left untouched


def test_database_without_label_tables(tmp_path):
    path = tmp_path / "other.sqlite"
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE things (x)")
    conn.commit()
    conn.close()
    with pytest.raises(LabelStoreError, match=re.escape(f"{path} is an SQLite database but not")):
        LabelStore(path)
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT)")
    conn.execute("INSERT INTO meta VALUES ('schema_version', '1')")
    conn.commit()
    conn.close()
    with pytest.raises(LabelStoreError, match=re.escape("lacks the tables ['queries', 'answers']")):
        LabelStore(path)


def test_create_false_and_closed(tmp_path):
    path = tmp_path / "missing.sqlite"
    with pytest.raises(LabelStoreError, match=re.escape(f"no label store at {path}")):
        LabelStore(path, create=False)
    assert not path.exists()
    store = LabelStore(path)
    store.close()
    store.close()
    assert store.closed
    with pytest.raises(LabelStoreError, match=re.escape(f"label store {path} is closed")):
        len(store)
    assert issubclass(LabelStoreError, PrefenvsError)


def test_content_id_collision_is_detected(store):
    query, answer = _pairs()[2]
    store.add_query(query)
    store._conn.execute("UPDATE queries SET payload = '{}' WHERE id = ?", (query.query_id,))
    with pytest.raises(LabelStoreError, match=re.escape("already holds a different query")):
        store.add_query(query)


def test_threads_share_one_store(store):
    query, _ = _pairs()[2]
    errors = []

    def work(k):
        try:
            for _ in range(5):
                store.record_answer(query, RatingAnswer(1 + k), f"t{k}")
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=30)
    assert not errors
    assert [r.seq for r in store.answers()] == list(range(1, 21))
    assert all(store.count(teacher=f"t{k}") == 5 for k in range(4))


# --------------------------------------------------------------------------------- kill test
def _load_writer():
    spec = importlib.util.spec_from_file_location("_oracles_writer", HERE / "_writer.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _lines(stream, out):
    for line in stream:
        out.put(line)
    out.put(None)  # EOF


def test_killed_writer_loses_no_committed_answer(tmp_path):
    writer = _load_writer()
    path = tmp_path / "labels.sqlite"
    proc = subprocess.Popen(
        [sys.executable, str(HERE / "_writer.py"), str(path), "1000000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
    )
    lines: queue.Queue = queue.Queue()
    reader = threading.Thread(target=_lines, args=(proc.stdout, lines), daemon=True)
    reader.start()
    acked = []
    eof = False
    try:
        while len(acked) < 30:
            line = lines.get(timeout=120)  # generous: the first answer waits for imports
            if line is None:
                eof = True
                break
            acked.append(line)
            if len(acked) == 10:
                # Another process-level connection can read while the writer writes (WAL).
                with LabelStore(path, create=False) as other:
                    assert len(other) >= 10
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    assert not eof, f"writer exited early: {proc.stderr.read()}"
    assert proc.returncode == -signal.SIGKILL
    # Everything the writer printed before it died was acknowledged after its commit.
    while True:
        line = lines.get(timeout=60)
        if line is None:
            break
        acked.append(line)
    reader.join(timeout=60)
    proc.stdout.close()
    proc.stderr.close()
    acked = [line for line in acked if line.endswith("\n")]  # a torn last line is no ack
    assert len(acked) >= 30

    conn = sqlite3.connect(path)
    try:
        assert conn.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
        raw = dict(conn.execute("SELECT seq, payload FROM answers").fetchall())
    finally:
        conn.close()
    with LabelStore(path, create=False) as store:
        store.check_integrity()
        stored = {row.seq: row for row in store.answers()}
        assert len(stored) >= len(acked)
        assert sorted(stored) == list(range(1, len(stored) + 1))
        for line in acked:
            seq_s, i_s, payload = line.rstrip("\n").split(" ", 2)
            seq, i = int(seq_s), int(i_s)
            assert raw[seq] == payload
            assert stored[seq].answer == writer.answer_for(i)
            assert stored[seq].query_id == writer.query_for(i).query_id
            assert stored[seq].teacher == writer.TEACHER
        assert store.get_query(writer.query_for(0).query_id) == writer.query_for(0)
        # The store takes new answers after the crash.
        n = len(store)
        seq = store.record_answer(writer.query_for(1), RatingAnswer(5), "after-crash")
        assert seq == n + 1
    with LabelStore(path, create=False) as store:
        assert store.latest_answer(writer.query_for(1).query_id).teacher == "after-crash"


def test_store_creates_missing_parent_folders(tmp_path):
    from oracles import LabelStore

    path = tmp_path / "run" / "nested" / "labels.sqlite"
    with LabelStore(path) as store:
        assert len(store) == 0
    assert path.is_file()
