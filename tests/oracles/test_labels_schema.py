"""The labels-file schema: shipped, checked on import, true to every kind and to the docs page."""

import io
import json
import re
from fnmatch import fnmatch
from importlib import resources
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from oracles import (
    Choice,
    ChoiceAnswer,
    Comparison,
    ComparisonAnswer,
    Highlight,
    LabelStore,
    Option,
    Ranking,
    RankingAnswer,
    Rating,
    RatingAnswer,
    ReplayTeacher,
)
from oracles.labels import jsonl, schema
from oracles.labels.jsonl import LabelFileError, LabelRecord, import_labels
from oracles.labels.schema import labels_schema, schema_errors
from prefenvs.experiments.cli import main

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "labels-format.md"


def _options(k, segments=False):
    rng = np.random.default_rng(k)
    return tuple(Option(rng.normal(size=(5, 3)), rng.random(2),
                        preference=None if segments else rng.random(2),
                        weights=None if segments else rng.normal(size=4),
                        meta={"segment": i} if segments else {"front_index": i})
                 for i in range(k))


KINDS = [
    (Choice(_options(3), screen="refined", allow_back=True, context={"task": "reach"}),
     ChoiceAnswer(None, back=True)),
    (Choice(_options(4, segments=True)), ChoiceAnswer(3)),
    (Rating(np.arange(12, dtype=np.int64).reshape(6, 2), scale=(0, 10)), RatingAnswer(7)),
    (Rating(np.ones((4, 1), dtype=np.float32)), RatingAnswer(1)),
    (Comparison(np.zeros((6, 2)), np.ones((6, 2)), features=("speed", "safety"),
                context={"step": 3}),
     ComparisonAnswer(0.5, text="both\nfine", per_objective=(None, 1.0),
                      highlights=(Highlight("speed", 0, 1, 6, False),
                                  Highlight(1, 1, 0, 2, True)))),
    (Comparison(np.zeros((3, 1)), -np.zeros((3, 1))), ComparisonAnswer(None)),
    (Ranking(_options(3), complete=False, ties=True), RankingAnswer(((1, 2),))),
    (Ranking(_options(2, segments=True)), RankingAnswer.from_order([1, 0])),
]


def _line(query, answer, **kw):
    return LabelRecord(kw.get("seq", 1), kw.get("teacher", "human:a"),
                       kw.get("created", 1_765_674_000.5), query, answer).to_line()


def test_the_schema_is_valid_and_shipped_with_the_package():
    jsonschema.Draft202012Validator.check_schema(labels_schema())
    shipped = resources.files("oracles.labels").joinpath(schema.SCHEMA_FILE)
    assert shipped.is_file()
    tomllib = pytest.importorskip("tomllib", reason="tomllib is in the standard library from 3.11")
    data = tomllib.loads((REPO / "pyproject.toml").read_text())
    patterns = data["tool"]["setuptools"]["package-data"]["oracles"]
    assert any(fnmatch(f"labels/{schema.SCHEMA_FILE}", p) for p in patterns)
    assert any(d.startswith("jsonschema") for d in data["project"]["dependencies"])
    defs = labels_schema()["$defs"]
    assert {f"query_{k}" for k in ("choice", "rating", "comparison", "ranking")} <= set(defs)
    assert "features" in defs["query_comparison"]["properties"]


@pytest.mark.parametrize("query,answer", KINDS, ids=[f"{q.kind}{i}" for i, (q, _) in
                                                      enumerate(KINDS)])
def test_every_kind_as_exported_matches_the_schema_and_imports(tmp_path, query, answer):
    line = _line(query, answer)
    assert schema_errors(json.loads(line)) == []
    with LabelStore(tmp_path / "l.sqlite") as db:
        assert import_labels(io.StringIO(line), db) == (1, 0)
        assert db.answers()[0].answer == answer


@pytest.mark.parametrize("edit,where", [
    (lambda o: o["query"]["rollout"].update(dtype="float64"), "at query.rollout.dtype"),
    (lambda o: o["query"].update(scale=[1, 5, 9]), "at query.scale"),
    (lambda o: o["answer"].update(stars="4"), "at answer.stars"),
    (lambda o: o["query"].update(kind="poll"), "at query.kind"),
    (lambda o: o.update(query_id="ABC"), "at query_id"),
])
def test_the_importer_refuses_a_line_the_schema_refuses(tmp_path, edit, where):
    obj = json.loads(_line(Rating(np.ones((4, 1))), RatingAnswer(3)))
    edit(obj)
    with pytest.raises(LabelFileError, match=f"line 1: does not match the labels schema .*{where}"):
        import_labels(io.StringIO(json.dumps(obj)), tmp_path / "l.sqlite")
    assert not (tmp_path / "l.sqlite").exists()


def test_the_schema_check_is_what_refuses_a_dtype_name(tmp_path, monkeypatch):
    """numpy reads "float64", so without the schema check the line would import."""
    obj = json.loads(_line(Rating(np.ones((4, 1))), RatingAnswer(3)))
    obj["query"]["rollout"]["dtype"] = "float64"
    with pytest.raises(LabelFileError, match="schema"):
        import_labels(io.StringIO(json.dumps(obj)), tmp_path / "a.sqlite")
    monkeypatch.setattr(jsonl, "check_line", lambda obj: None)
    assert import_labels(io.StringIO(json.dumps(obj)), tmp_path / "b.sqlite") == (1, 0)


def _doc_examples() -> list[dict]:
    blocks = re.findall(r"^```json\n(.*?)^```", DOC.read_text(), re.S | re.M)
    return [json.loads(b) for b in blocks]


def test_the_docs_page_shows_one_real_example_per_kind(tmp_path):
    examples = _doc_examples()
    assert sorted(e["query"]["kind"] for e in examples) == ["choice", "comparison", "ranking",
                                                            "rating"]
    text = "\n".join(json.dumps(e) for e in examples)
    with LabelStore(tmp_path / "l.sqlite") as db:
        assert import_labels(io.StringIO(text), db) == (4, 0)
    comparison = next(e for e in examples if e["query"]["kind"] == "comparison")
    assert comparison["query"]["features"] and "`features`" in DOC.read_text()


# --------------------------------------------------------------- a failed import creates nothing
def test_a_failed_import_creates_no_store_nor_folder(tmp_path, capsys):
    q = Comparison(np.zeros((3, 1)), np.ones((3, 1)))
    contradictory = "\n".join([_line(q, ComparisonAnswer(1.0)), _line(q, ComparisonAnswer(0.0))])
    target = tmp_path / "new" / "deeper" / "labels.sqlite"
    with pytest.raises(LabelFileError, match="contradicts line 1"):
        import_labels(io.StringIO(contradictory), target)
    assert list(tmp_path.iterdir()) == []  # no store, no folders, no temporary file
    bad = tmp_path / "bad.jsonl"
    bad.write_text(contradictory + "\n")
    target = tmp_path / "labels.sqlite"  # the CLI refuses a missing folder (as `label` does)
    assert main(["labels", "import", str(bad), "--store", str(target)]) == 2
    assert "contradicts line 1" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.jsonl"]
    bad.write_text(_line(q, ComparisonAnswer(1.0)) + "\n{not json\n")
    assert main(["labels", "import", str(bad), "--store", str(target)]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.jsonl"]  # the CLI made none
    bad.write_text(_line(q, ComparisonAnswer(1.0)) + "\n")
    assert main(["labels", "import", str(bad), "--store", str(target)]) == 0
    assert f"created new store at {target}" in capsys.readouterr().err
    with LabelStore(target) as db:
        assert len(db) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.jsonl", "labels.sqlite"]


# ----------------------------------------------------------------- ReplayTeacher.remaining
def test_remaining_counts_down_in_the_default_content_mode(tmp_path):
    r1, r2 = Rating(np.zeros((3, 1))), Rating(np.ones((3, 1)))
    with LabelStore(tmp_path / "l.sqlite") as db:
        db.record_answer(r1, RatingAnswer(2), "human:a", created=1.0)
        db.record_answer(r1, RatingAnswer(3), "human:a", created=2.0)  # asked twice
        db.record_answer(r2, RatingAnswer(5), "human:b", created=3.0)
        replay = ReplayTeacher(db)
        assert replay.match == "content" and replay.remaining == 3
        assert replay.rate(r2) == RatingAnswer(5) and replay.remaining == 2
        assert replay.rate(r1) == RatingAnswer(2) and replay.remaining == 1
        assert replay.rate(r1) == RatingAnswer(3) and replay.remaining == 0
        assert replay.rate(r1) == RatingAnswer(3) and replay.remaining == 0  # the last again
        replay.reset()
        assert replay.remaining == 3
        only_b = ReplayTeacher(db, teacher="human:b")
        assert only_b.remaining == 1 and only_b.rate(r2) == RatingAnswer(5)
        assert only_b.remaining == 0
        in_order = ReplayTeacher(db, match="order")
        assert in_order.remaining == 3
        in_order.rate(r1)
        assert in_order.remaining == 2
