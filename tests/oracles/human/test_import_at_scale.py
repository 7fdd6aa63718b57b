"""Imports at scale (issue 38): a bar, one pass, no hidden store left behind by a signal."""

import io
import signal
import subprocess
import sys
import warnings

import pytest
from _human_queries import rating

from oracles import LabelStore, RatingAnswer
from oracles.labels import jsonl
from oracles.labels.jsonl import LabelRecord, import_labels


def _lines(n: int) -> list[str]:
    q = rating()
    return [LabelRecord(i, "human:alice", 1_700_000_000.0 + i, q, RatingAnswer(1 + i % 5)).to_line()
            for i in range(n)]


def _hidden(folder):
    return sorted(p.name for p in folder.iterdir() if ".import-" in p.name)


def test_one_teacher_answering_everything_is_not_quadratic(tmp_path):
    """The conflict check used the teacher index: each line scanned every earlier answer."""
    with LabelStore(tmp_path / "a.sqlite") as db:
        import_labels(io.StringIO("\n".join(_lines(5))), db)
        plans = []
        db._conn.set_trace_callback(plans.append)
        import_labels(io.StringIO("\n".join(_lines(8))), db)
        db._conn.set_trace_callback(None)
        selects = [s for s in plans if s.startswith("SELECT seq FROM answers")]
        assert selects and all("INDEXED BY answers_unique" in s for s in selects)
        plan = db._conn.execute("EXPLAIN QUERY PLAN " + selects[0]).fetchall()
        assert "answers_unique" in str(plan) and "answers_by_teacher" not in str(plan)
        assert len(db) == 8


def test_the_progress_bar_shows_on_stderr(tmp_path, capsys):
    path = tmp_path / "in.jsonl"
    path.write_text("\n".join(_lines(50)) + "\n")
    assert import_labels(path, tmp_path / "a.sqlite", progress_bar=True) == (50, 0)
    err = capsys.readouterr().err
    assert "checking in.jsonl" in err and "100%" in err
    import_labels(path, tmp_path / "b.sqlite")
    assert capsys.readouterr().err == ""  # off by default


_SLOW_IMPORT = """
import signal, sys
# as from a terminal: a suite started under nohup would hand its SIGHUP's SIG_IGN down, and an
# import respects an ignored signal (it keeps going, as nohup asks)
signal.signal(signal.SIGHUP, signal.SIG_DFL); signal.signal(signal.SIGTERM, signal.SIG_DFL)
from oracles.labels import jsonl
real = jsonl._encoded
def slow(line, where):
    if where.endswith(" line 200"):
        print("writing", flush=True)
        import time; time.sleep(60)
    return real(line, where)
jsonl._encoded = slow
jsonl.LabelStore._insert_answers_real = jsonl.LabelStore._insert_answers
def stall(self, conn, rows, on_duplicate):
    n = self._insert_answers_real(conn, rows, on_duplicate)
    print("in the transaction", flush=True)
    import time; time.sleep(60)
    return n
if sys.argv[3] == "write":
    jsonl._encoded = real
    jsonl.LabelStore._insert_answers = stall
jsonl.import_labels(sys.argv[1], sys.argv[2])
"""


@pytest.mark.parametrize("stage", ["read", "write"])
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_a_signal_removes_the_hidden_store_and_still_ends_the_process(tmp_path, stage, sig):
    path = tmp_path / "in.jsonl"
    path.write_text("\n".join(_lines(300)) + "\n")
    store = tmp_path / "runs" / "labels.sqlite"
    proc = subprocess.Popen([sys.executable, "-c", _SLOW_IMPORT, str(path), str(store), stage],
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() in ("writing", "in the transaction")
    if stage == "write":
        assert _hidden(store.parent)  # the hidden store exists while it is written
    proc.send_signal(sig)
    assert proc.wait(timeout=30) == -sig  # ended by the signal, as without the clean-up
    assert not store.exists()
    assert not (tmp_path / "runs").exists()  # nor the folder the import made


def test_a_stale_hidden_store_is_reported_by_the_next_import(tmp_path):
    path = tmp_path / "in.jsonl"
    path.write_text("\n".join(_lines(3)) + "\n")
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".labels.sqlite.import-{dead.pid}-0a1b2c3d"
    stale.write_bytes(b"x" * 2_000_000)
    (tmp_path / f"{stale.name}-wal").write_bytes(b"y" * 1_000)
    live = tmp_path / f".labels.sqlite.import-{__import__('os').getpid()}-00000000"
    live.write_bytes(b"")  # an import running now: not stale
    with pytest.warns(UserWarning, match="1 stale temporary store") as caught:
        assert import_labels(path, tmp_path / "labels.sqlite") == (3, 0)
    message = str(caught[0].message)
    assert stale.name in message and "2.0 MB" in message and "rm " in message
    assert f"{stale}-wal" in message and live.name not in message
    assert stale.exists()  # reported, not deleted
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        import_labels(path, tmp_path / "other.sqlite")  # nothing stale beside this one
    with pytest.warns(UserWarning, match="stale"):
        assert jsonl.report_stale_imports(tmp_path / "labels.sqlite") == [stale]
