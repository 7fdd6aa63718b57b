"""Imports under hostile input and concurrency: all or nothing, idempotent, clear errors."""

import io
import json
import subprocess
import sys

import pytest
from _human_queries import choice, comparison, rating

from oracles import (
    ChoiceAnswer,
    ComparisonAnswer,
    LabelStore,
    RatingAnswer,
    RecordingTeacher,
    ReplayTeacher,
)
from oracles.human import TerminalTeacher, WebTeacher
from oracles.labels import jsonl
from oracles.labels.jsonl import LabelFileError, LabelRecord, export_labels, import_labels
from prefenvs.experiments.cli import main


def _lines(n: int, teacher: str = "human:alice") -> list[str]:
    q = rating()
    return [LabelRecord(i, teacher, 1_700_000_000.0 + i, q, RatingAnswer(1 + i % 5)).to_line()
            for i in range(n)]


def _snapshot(path):
    with LabelStore(path) as db:
        return [(a.seq, a.query_id, a.teacher, a.created, a.answer) for a in db.answers()]


@pytest.mark.parametrize("field, value, message", [
    ("created", "NaN", "NaN is not allowed"),
    ("created", "1e400", "overflows a float64"),
    ("created", "-Infinity", "-Infinity is not allowed"),
    ("seq", "1" * 5000, "not JSON"),  # over Python's 4300-digit limit
    ("seq", "-1", "seq must be an int in [0, 2**63 - 1]"),
    ("version", "true", "version True"),
    ("teacher", json.dumps("x" * 300), "teacher must be a str of 1 to 256 characters"),
    ("query_id", "[1]", "query_id must be a str"),
    ("answer", "[" * 100_000 + "]" * 100_000, "not JSON"),  # nested too deep
])
def test_a_bad_field_anywhere_rejects_the_whole_file(tmp_path, field, value, message):
    lines = _lines(5)
    obj = json.loads(lines[3])
    raw = json.dumps(obj).replace(f'"{field}": {json.dumps(obj[field])}', f'"{field}": {value}')
    assert raw != json.dumps(obj)
    path = tmp_path / "in.jsonl"
    path.write_text("\n".join([*lines[:3], raw, lines[4]]) + "\n", encoding="utf-8")
    store = tmp_path / "dst.sqlite"
    import_labels(io.StringIO(_lines(1, "human:zed")[0]), store)
    before = _snapshot(store)
    with pytest.raises(LabelFileError, match="in.jsonl line 4") as info:
        import_labels(path, store)
    assert message in str(info.value)
    assert _snapshot(store) == before  # the three good lines before it were not written


def test_a_reason_over_4000_characters_and_a_file_over_the_limit_are_refused(tmp_path, monkeypatch):
    q = comparison()
    line = LabelRecord(1, "human:a", 1.0, q, ComparisonAnswer(1.0, text="x" * 4001)).to_line()
    with pytest.raises(LabelFileError, match="4001 characters, longer than the limit of 4000"):
        import_labels(io.StringIO(line), tmp_path / "a.sqlite")
    ok = LabelRecord(1, "human:a", 1.0, q, ComparisonAnswer(1.0, text="x" * 4000)).to_line()
    assert import_labels(io.StringIO(ok), tmp_path / "a.sqlite") == (1, 0)
    assert jsonl.MAX_IMPORT_BYTES == 60 * 2**20
    path = tmp_path / "big.jsonl"
    path.write_text("\n".join(_lines(40)) + "\n")
    monkeypatch.setattr(jsonl, "MAX_IMPORT_BYTES", path.stat().st_size - 1)
    with pytest.raises(LabelFileError, match="larger than the import limit"):
        import_labels(path, tmp_path / "b.sqlite")
    with pytest.raises(LabelFileError, match="larger than the import limit"):
        import_labels(io.StringIO(path.read_text()), tmp_path / "b.sqlite")
    assert len(LabelStore(tmp_path / "b.sqlite")) == 0


def test_a_failure_while_writing_leaves_the_store_as_it_was(tmp_path, monkeypatch):
    store = tmp_path / "dst.sqlite"
    import_labels(io.StringIO(_lines(1, "human:zed")[0]), store)
    before = _snapshot(store)
    calls = []
    original = LabelStore._insert_answers

    def failing(self, conn, rows, on_duplicate):
        calls.append(len(rows))
        original(self, conn, rows[:3], on_duplicate)  # the queries and 3 answers are written
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(LabelStore, "_insert_answers", failing)
    with pytest.raises(OSError, match="disk full"):
        import_labels(io.StringIO("\n".join(_lines(6))), store)
    monkeypatch.undo()
    assert calls == [6] and _snapshot(store) == before


_IMPORTER = """
import sys
from oracles.labels.jsonl import import_labels
sys.stdout.write(repr(import_labels(sys.argv[1], sys.argv[2])))
"""


def test_two_imports_at_once_store_each_answer_once(tmp_path):
    path = tmp_path / "in.jsonl"
    path.write_text("\n".join(_lines(400)) + "\n")
    store = tmp_path / "dst.sqlite"
    LabelStore(store).close()
    procs = [subprocess.Popen([sys.executable, "-c", _IMPORTER, str(path), str(store)],
                              stdout=subprocess.PIPE, text=True) for _ in range(3)]
    counts = sorted(eval(p.communicate(timeout=60)[0]) for p in procs)  # noqa: S307
    assert all(p.returncode == 0 for p in procs)
    assert counts == [(0, 400), (0, 400), (400, 0)]  # one import wrote, the others skipped all
    with LabelStore(store) as db:
        assert len(db) == 400


def test_cli_export_to_a_folder_and_import_under_a_file_are_clear_errors(tmp_path, capsys):
    src = tmp_path / "src.sqlite"
    import_labels(io.StringIO("\n".join(_lines(3))), src)
    folder = tmp_path / "out"
    folder.mkdir()
    assert main(["labels", "export", "--store", str(src), "--out", str(folder)]) == 2
    assert "it is a folder" in capsys.readouterr().err
    assert list(folder.iterdir()) == []
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temp file
    (tmp_path / "file").write_text("x")
    good = tmp_path / "good.jsonl"
    assert main(["labels", "export", "--store", str(src), "--out", str(good)]) == 0
    capsys.readouterr()
    under_a_file = tmp_path / "file" / "x.sqlite"
    assert main(["labels", "import", str(good), "--store", str(under_a_file)]) == 2
    assert "its parent" in capsys.readouterr().err
    new = tmp_path / "new" / "x.sqlite"  # a missing folder: refused, as `label` refuses it
    assert main(["labels", "import", str(good), "--store", str(new)]) == 2
    assert "its folder" in capsys.readouterr().err and not new.parent.exists()
    new.parent.mkdir()
    assert main(["labels", "import", str(good), "--store", str(new)]) == 0
    out = capsys.readouterr()
    assert f"created new store at {new}" in out.err and "imported 3 answers" in out.out
    assert main(["label", "--store", str(tmp_path / "missing" / "dir" / "x.sqlite")]) == 2
    assert "its folder" in capsys.readouterr().err
    assert not (tmp_path / "missing").exists()


def test_replayed_answers_keep_their_original_teacher_when_recorded_again(tmp_path):
    src, dst = tmp_path / "src.sqlite", tmp_path / "dst.sqlite"
    with LabelStore(src) as db:
        db.record_answer(rating(), RatingAnswer(4), "human:alice")
        db.record_answer(comparison(), ComparisonAnswer(0.0), "human:bob")
    for match in ("content", "order"):
        with ReplayTeacher(src, match=match) as replay, RecordingTeacher(replay, dst) as rec:
            assert rec.rate(rating()) == RatingAnswer(4)
            assert rec.compare(comparison()) == ComparisonAnswer(0.0)
        with LabelStore(dst) as db:
            assert [a.teacher for a in db.answers()][-2:] == ["human:alice", "human:bob"]
        # ... and through an export and import of the re-recorded store
        buf = io.StringIO()
        export_labels(dst, buf)
        assert {json.loads(x)["teacher"] for x in buf.getvalue().splitlines()} == {
            "human:alice", "human:bob"}


def test_terminal_and_web_teachers_are_recorded_as_the_person(tmp_path):
    inp = io.StringIO("4\n")
    with RecordingTeacher(TerminalTeacher(input=inp, output=io.StringIO(), labeller="alice",
                                          open_media=None), tmp_path / "t.sqlite") as rec:
        rec.rate(rating())
    with LabelStore(tmp_path / "t.sqlite") as db:
        assert db.teachers() == ["human:alice"]
    with pytest.raises(ValueError, match="labeller must be 1-64"):
        TerminalTeacher(labeller="<b>")
    with LabelStore(tmp_path / "w.sqlite") as page_store:
        page_store.record_answer(choice(), ChoiceAnswer(1), "human:carol")
        web = WebTeacher(page_store, timeout=1, verbose=0)
        with RecordingTeacher(web, tmp_path / "copy.sqlite") as rec:
            rec.choose(choice())
    with LabelStore(tmp_path / "copy.sqlite") as db:
        assert db.teachers() == ["human:carol"]
