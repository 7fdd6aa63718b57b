"""The page and the importer read strict JSON only, and refuse text the store could not show.

Each case here was a defect: a lone surrogate stored (then GET /history was 500 for everyone),
long integers giving 500 or a traceback, a BOM, UTF-16/32 or duplicate keys read as if fine,
1e-400 stored as 0.0, teacher ids with control or bidi characters, a negative ``created``,
and two contradictory answers of one teacher at one time both stored.
"""

import io
import json
import sqlite3

import pytest
from _human_queries import comparison, rating

from oracles import ComparisonAnswer, LabelStore, RatingAnswer
from oracles.human import create_app
from oracles.labels.jsonl import LabelFileError, LabelRecord, import_labels
from oracles.serialization import strict_loads

TOKEN = "strict-token-0123456789"
RATING = '{"labeller": "a", "answer": {"stars": 3}}'


@pytest.fixture
def app(tmp_path):
    app = create_app(tmp_path / "labels.sqlite", token=TOKEN)
    store = app.config["LABEL_STORE"]
    store.add_query(rating())
    store.add_query(comparison())
    yield app
    store.close()


def _client(app):
    client = app.test_client()
    client.environ_base["HTTP_X_PREFENVS_TOKEN"] = TOKEN
    return client


def _post(app, query, body):
    return _client(app).post(f"/api/answer/{query.query_id}", data=body,
                             content_type="application/json")


def _comparison_body(answer: str) -> str:
    return '{"labeller": "a", "answer": ' + answer + "}"


BAD_BODIES = [
    ("lone surrogate escape", comparison, _comparison_body('{"mu": 1.0, "text": "a\\ud800b"}'),
     "lone surrogate"),
    ("lone surrogate bytes", comparison,
     _comparison_body('{"mu": 1.0, "text": "a').encode() + b"\xed\xa0\x80" + b'b"}}',
     "not UTF-8"),
    ("low surrogate alone", comparison, _comparison_body('{"mu": 1.0, "text": "\\udc00"}'),
     "lone surrogate"),
    ("surrogate in a key", rating, '{"labeller": "a", "answer": {"\\ud800": 1}}',
     "lone surrogate"),
    ("310-digit mu", comparison, _comparison_body('{"mu": 1' + "0" * 309 + "}"), "out of range"),
    ("4300-digit mu", comparison, _comparison_body('{"mu": ' + "9" * 4300 + "}"), "out of range"),
    ("long int in per_objective", comparison,
     _comparison_body('{"mu": 1.0, "per_objective": [1' + "0" * 400 + ", null]}"),
     "out of range"),
    ("mu 1e-400 (underflow)", comparison, _comparison_body('{"mu": 1e-400}'), "underflows"),
    ("duplicate key (last would win)", rating,
     '{"labeller": "a", "labeller": "mallory", "answer": {"stars": 3}}', "duplicate key"),
    ("duplicate key inside the answer", rating,
     '{"labeller": "a", "answer": {"stars": 3, "stars": 5}}', "duplicate key"),
    ("UTF-8 with a BOM", rating, b"\xef\xbb\xbf" + RATING.encode(), "byte-order mark"),
    ("UTF-16 with a BOM", rating, RATING.encode("utf-16"), "UTF-16"),
    ("UTF-16-LE without a BOM", rating, RATING.encode("utf-16-le"), "UTF-16 or UTF-32"),
    ("UTF-16-BE without a BOM", rating, RATING.encode("utf-16-be"), "UTF-16 or UTF-32"),
    ("UTF-32 with a BOM", rating, RATING.encode("utf-32"), "UTF-32"),
    ("UTF-32-LE without a BOM", rating, RATING.encode("utf-32-le"), "UTF-16 or UTF-32"),
]


@pytest.mark.parametrize("name,query,body,message", BAD_BODIES, ids=[b[0] for b in BAD_BODIES])
def test_the_page_refuses_what_is_not_strict_json_with_400(app, name, query, body, message):
    r = _post(app, query(), body)
    assert r.status_code == 400, r.get_data(as_text=True)[:300]
    assert message in r.get_json()["error"]
    assert len(r.get_json()["error"]) < 600
    assert len(app.config["LABEL_STORE"]) == 0
    assert _client(app).get("/history").status_code == 200


def test_valid_unicode_and_numbers_at_the_edges_are_still_accepted(app):
    text = "caf\u00e9 \U0001f600 \u05d0"  # accents, an astral emoji (a surrogate PAIR), Hebrew
    r = _post(app, comparison(), _comparison_body(json.dumps({"mu": 1.0, "text": text})))
    assert r.status_code == 200, r.get_data(as_text=True)
    assert app.config["LABEL_STORE"].answers()[0].answer.text == text
    assert _client(app).get("/history").status_code == 200
    assert strict_loads("5e-324") == 5e-324  # the smallest subnormal is a float64, not 0
    assert strict_loads("[0.0, -0.0, 0e400, 0]") == [0.0, 0.0, 0.0, 0]
    assert strict_loads("1e308") == 1e308
    assert strict_loads(str(10**308)) == 10**308
    assert strict_loads('"\\ud83d\\ude00"') == "\U0001f600"  # an escaped pair is one character


def test_history_survives_a_stored_lone_surrogate(app):
    """A store written before this check (or by raw SQL) must not break the page for everyone."""
    store = app.config["LABEL_STORE"]
    store.record_answer(comparison(), ComparisonAnswer(1.0, text="fine"), "human:a")
    bad = json.dumps({"kind": "comparison", "mu": 0.0, "text": "a\ud800b", "per_objective": None,
                      "highlights": []})  # json.dumps escapes it: how the old page stored it
    with sqlite3.connect(store.path) as raw:
        raw.execute("INSERT INTO answers(query_id, teacher, created, payload) VALUES (?, ?, ?, ?)",
                    (comparison().query_id, "human:b", 2.0, bad))
    r = _client(app).get("/history")
    assert r.status_code == 200
    html = r.get_data(as_text=True)
    assert "fine" in html and "a\ufffdb" in html  # shown, the surrogate as U+FFFD


def test_python_api_refuses_lone_surrogates_too():
    with pytest.raises(ValueError, match="lone surrogate"):
        ComparisonAnswer(1.0, text="a\ud800b")
    with pytest.raises(ValueError, match="lone surrogate"):
        rating().__class__(rating().rollout, context={"note": "\udfff"})


# ------------------------------------------------------------------------------- the importer
def _line(teacher="human:alice", created=1_700_000_000.0, answer=None, query=None, seq=1):
    return LabelRecord(seq, teacher, created, query or rating(),
                       answer or RatingAnswer(4)).to_line()


def _with(line: str, key: str, raw: str) -> str:
    obj = json.loads(line)
    marker = "\u0000MARK\u0000"
    obj[key] = marker
    return json.dumps(obj).replace(json.dumps(marker), raw)


IMPORT_BAD = [
    ("created = 1 and 400 zeros", _with(_line(), "created", "1" + "0" * 400), "out of range"),
    ("created = 1e300", _with(_line(), "created", "1e300"), "created must be a Unix time"),
    ("negative created", _line(created=-1.0), "created must be a Unix time in seconds in [0,"),
    ("newline in teacher", _line(teacher="human:a\nhuman:root"), "control character"),
    ("NUL in teacher", _line(teacher="human:a\x00"), "control character"),
    ("right-to-left override in teacher", _line(teacher="human:\u202eecila"),
     "bidirectional override"),
    ("lone surrogate in a reason",
     _line(query=comparison(), answer=ComparisonAnswer(1.0, text="ok")).replace(
         '"text":"ok"', '"text":"a\\ud800b"'), "lone surrogate"),
    ("duplicate key", _line().replace('{"answer":', '{"seq":1,"answer":', 1), "duplicate key"),
    ("underflow", _with(_line(), "created", "1e-400"), "underflows"),
]


@pytest.mark.parametrize("name,line,message", IMPORT_BAD, ids=[b[0] for b in IMPORT_BAD])
def test_the_importer_refuses_the_line_and_writes_nothing(tmp_path, name, line, message):
    store = tmp_path / "labels.sqlite"
    import_labels(io.StringIO(_line(teacher="human:zed")), store)
    with pytest.raises(LabelFileError, match="line 2") as info:
        import_labels(io.StringIO(_line(seq=0) + "\n" + line + "\n"), store)
    assert message in str(info.value)
    with LabelStore(store) as db:
        assert [a.teacher for a in db.answers()] == ["human:zed"]


def test_the_importer_refuses_raw_surrogate_bytes_in_a_file(tmp_path):
    path = tmp_path / "in.jsonl"
    line = _line(query=comparison(), answer=ComparisonAnswer(1.0, text="ok")).encode()
    path.write_bytes(line.replace(b'"text":"ok"', b'"text":"a\xed\xa0\x80b"') + b"\n")
    with pytest.raises(LabelFileError, match="not UTF-8"):
        import_labels(path, tmp_path / "labels.sqlite")
    assert not (tmp_path / "labels.sqlite").exists()


def test_two_different_answers_of_one_teacher_at_one_time_are_refused(tmp_path):
    q, when = comparison(), 1_700_000_000.0
    right = _line(query=q, answer=ComparisonAnswer(1.0), created=when, seq=1)
    left = _line(query=q, answer=ComparisonAnswer(0.0), created=when, seq=2)
    store = tmp_path / "labels.sqlite"
    with pytest.raises(LabelFileError, match="line 3: contradicts line 1") as info:
        import_labels(io.StringIO(f"{right}\n\n{left}\n"), store)
    assert "the earlier answer is the one kept" in str(info.value)
    assert not store.exists()
    assert import_labels(io.StringIO(right), store) == (1, 0)
    with pytest.raises(LabelFileError, match="line 1: contradicts answer seq 1 already in"):
        import_labels(io.StringIO(left), store)
    with LabelStore(store) as db:  # the first answer stays, alone
        assert [a.answer for a in db.answers()] == [ComparisonAnswer(1.0)]
    assert import_labels(io.StringIO(right), store) == (0, 1)  # an exact repeat is a duplicate
    other_time = _line(query=q, answer=ComparisonAnswer(0.0), created=when + 1, seq=3)
    other_teacher = _line(query=q, answer=ComparisonAnswer(0.0), created=when,
                          teacher="human:bob", seq=4)
    assert import_labels(io.StringIO(f"{other_time}\n{other_teacher}"), store) == (2, 0)


def test_the_store_refuses_unprintable_teacher_ids(tmp_path):
    with LabelStore(tmp_path / "l.sqlite") as db:
        for bad in ("a\nb", "a\x00", "\u202ea", "a\u2066b", "a\u2028b", "a\ud800"):
            with pytest.raises(ValueError, match="teacher"):
                db.record_answer(rating(), RatingAnswer(3), bad)
        db.record_answer(rating(), RatingAnswer(3), "human:jos\u00e9")  # letters of any script
        assert len(db) == 1
