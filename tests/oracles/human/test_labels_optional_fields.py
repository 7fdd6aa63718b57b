"""A labels file's comparison answers need only ``mu``: ``text``, ``per_objective`` and
``highlights`` may be left out (a hand-written file, or another tool's)."""

import json

import pytest
from _human_queries import comparison

from oracles import ComparisonAnswer, LabelStore, ReplayTeacher
from oracles.labels.jsonl import LabelFileError, LabelRecord, import_labels


def _line(answer: dict) -> str:
    record = json.loads(LabelRecord(1, "human:bob", 1_700_000_000.0, comparison(),
                                    ComparisonAnswer(0.0)).to_line())
    record["answer"] = answer
    return json.dumps(record)


@pytest.mark.parametrize("answer, expected", [
    ({"kind": "comparison", "mu": 1.0}, ComparisonAnswer(1.0)),
    ({"kind": "comparison", "mu": 0.5, "text": "both fine"}, ComparisonAnswer(0.5, "both fine")),
    ({"kind": "comparison", "mu": 0.0, "per_objective": [0.0, None]},
     ComparisonAnswer(0.0, per_objective=(0.0, None))),
    ({"kind": "comparison", "mu": None}, ComparisonAnswer(None)),  # skipped
])
def test_import_accepts_answers_without_the_optional_fields(tmp_path, answer, expected):
    path = tmp_path / "labels.jsonl"
    path.write_text(_line(answer) + "\n")
    with LabelStore(tmp_path / "labels.sqlite") as store:
        assert import_labels(path, store) == (1, 0)
        (stored,) = store.answers()
    assert stored.answer == expected
    if expected.mu is not None:  # and the replayed answer is the one in the file
        assert ReplayTeacher(tmp_path / "labels.sqlite").compare(comparison()) == expected


@pytest.mark.parametrize("answer, message", [
    ({"kind": "comparison"}, "at answer: 'mu' is a required property"),
    ({"kind": "comparison", "mu": 1.0, "reason": "x"}, "at answer: Additional properties are "
     "not allowed \\('reason' was unexpected\\)"),
    ({"kind": "comparison", "mu": 1.0, "highlights": {}},
     "at answer.highlights: {} is not of type 'array'"),
])
def test_mu_is_required_and_unknown_keys_still_refused(tmp_path, answer, message):
    path = tmp_path / "labels.jsonl"
    path.write_text(_line(answer) + "\n")
    with LabelStore(tmp_path / "labels.sqlite") as store, \
            pytest.raises(LabelFileError, match=message):
        import_labels(path, store)
