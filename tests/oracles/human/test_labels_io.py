"""JSONL export/import of answers, the CLI around it, and replay from an exported file."""

import io
import json
import subprocess
import sys

import pytest
from _human_queries import choice, comparison, rating

from oracles import (
    ChoiceAnswer,
    ComparisonAnswer,
    Highlight,
    LabelStore,
    RatingAnswer,
    ReplayTeacher,
)
from oracles.errors import LabelStoreError, NoAnswerError
from oracles.labels.jsonl import (
    LabelFileError,
    export_labels,
    import_labels,
    read_labels,
    replay_from_file,
)
from oracles.serialization import canonical_json
from prefenvs.experiments.cli import main

ANSWERS = [
    (choice(), ChoiceAnswer(2), "human:alice"),
    (rating(), RatingAnswer(4), "human:bob"),
    (
        comparison(),
        ComparisonAnswer(
            1.0, text='é "quoted"\n<b>', per_objective=(0.0, None),
            highlights=(Highlight("speed", 1, 3, 9, True),),
        ),
        "human:alice",
    ),
    (rating(), RatingAnswer(2), "human:alice"),  # the same query answered twice
]


@pytest.fixture
def store(store):
    for i, (q, a, who) in enumerate(ANSWERS):
        store.record_answer(q, a, who, created=1_700_000_000.5 + i)
    store.add_query(choice("refined", allow_back=True))  # unanswered: not exported
    return store


def _rows(db):
    return [
        (s.query_id, s.teacher, s.created, canonical_json(s.answer.to_payload()),
         canonical_json(db.get_query(s.query_id).to_payload()))
        for s in db.answers()
    ]


def test_round_trip_is_exact_and_reimport_changes_nothing(store, tmp_path):
    path = tmp_path / "labels.jsonl"
    assert export_labels(store, path) == 4
    lines = path.read_text(encoding="utf-8").splitlines()
    first = json.loads(lines[0])
    assert sorted(first) == sorted(
        ["format", "version", "seq", "query_id", "teacher", "created", "query", "answer"]
    )
    assert first["answer"] == {"kind": "choice", "index": 2, "back": False}
    assert first["query_id"] == choice().query_id and first["created"] == 1_700_000_000.5
    with LabelStore(tmp_path / "dst.sqlite") as dst:
        assert import_labels(path, dst) == (4, 0)
        assert _rows(dst) == _rows(store)
        assert import_labels(path, dst) == (0, 4)
        assert len(dst) == 4
        with pytest.raises(LabelStoreError, match="on_duplicate='error'"):
            import_labels(path, dst, on_duplicate="error")
    only_bob = io.StringIO()
    assert export_labels(store, only_bob, teacher="human:bob") == 1
    assert read_labels(io.StringIO(only_bob.getvalue()))[0].answer == RatingAnswer(4)


def _tamper(line: str, **changes) -> str:
    obj = json.loads(line)
    obj.update(changes)
    return json.dumps(obj)


def test_a_malformed_line_is_named_and_nothing_is_imported(store, tmp_path):
    good = io.StringIO()
    export_labels(store, good)
    lines = good.getvalue().splitlines()
    bad_answer = json.loads(lines[1])
    bad_answer["answer"]["stars"] = 9
    cases = {
        "not JSON": "{oops",
        "expected an object with keys": json.dumps([1]),
        "is not the content id": _tamper(lines[0], query_id="0" * 16),
        "version": _tamper(lines[0], version=2),
        "stars must be in [1, 5]": json.dumps(bad_answer),
        "teacher must be": _tamper(lines[0], teacher=""),
    }
    for message, bad in cases.items():
        path = tmp_path / "bad.jsonl"
        path.write_text("\n".join([lines[0], lines[2], bad, lines[3]]) + "\n", encoding="utf-8")
        with LabelStore(tmp_path / "dst.sqlite") as dst:
            with pytest.raises(LabelFileError, match="bad.jsonl line 3") as info:
                import_labels(path, dst)
            assert message in str(info.value)
            assert len(dst) == 0 and dst.n_queries == 0


def test_replay_from_an_exported_file(store, tmp_path):
    path = tmp_path / "labels.jsonl"
    export_labels(store, path)
    teacher = replay_from_file(path)
    assert teacher.choose(choice()) == ChoiceAnswer(2)
    assert teacher.rate(rating()) == RatingAnswer(4)
    assert teacher.rate(rating()) == RatingAnswer(2)  # recorded order, as ReplayTeacher does
    with pytest.raises(NoAnswerError):
        teacher.choose(choice("refined", allow_back=True))
    teacher.close()
    ordered = replay_from_file(path, match="order", teacher="human:alice")
    assert isinstance(ordered, ReplayTeacher) and ordered.remaining == 3
    ordered.close()


def test_cli_export_and_import(store, tmp_path, capsys):
    out = tmp_path / "cli.jsonl"
    assert main(["labels", "export", "--store", str(store.path), "--out", str(out)]) == 0
    assert "wrote 4 answers" in capsys.readouterr().out
    dst = tmp_path / "cli.sqlite"
    assert main(["labels", "import", str(out), "--store", str(dst)]) == 0
    assert "imported 4 answers" in capsys.readouterr().out
    with LabelStore(dst, create=False) as db:
        assert _rows(db) == _rows(store)
    # stdout export through the console script, as a user would pipe it
    proc = subprocess.run(
        [sys.executable, "-m", "prefenvs.experiments.cli", "labels", "export", "--store", str(dst)],
        capture_output=True, text=True, check=True,
    )
    assert proc.stdout == out.read_text(encoding="utf-8")
    assert main(["labels", "export", "--store", str(tmp_path / "missing.sqlite")]) == 2
    assert "no label store" in capsys.readouterr().err
    (tmp_path / "junk.jsonl").write_text("nope\n")
    assert main(["labels", "import", str(tmp_path / "junk.jsonl"), "--store", str(dst)]) == 2
    assert "junk.jsonl line 1: not JSON" in capsys.readouterr().err
