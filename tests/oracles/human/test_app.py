"""The labelling app's validation: every bad request is a 4xx with a message, store unchanged."""

import json

import pytest
from _human_queries import choice, comparison, rating

from oracles import ChoiceAnswer, ComparisonAnswer, LabelStore, RatingAnswer
from oracles.human import create_app

TOKEN = "test-token-0123456789"


def _client(app):
    """A test client that sends the server's token with every request, as the page does."""
    client = app.test_client()
    client.environ_base["HTTP_X_PREFENVS_TOKEN"] = app.config["LABEL_TOKEN"]
    return client


@pytest.fixture
def app(tmp_path):
    app = create_app(tmp_path / "labels.sqlite", max_text=100, token=TOKEN)
    store = app.config["LABEL_STORE"]
    for q in (choice(), rating(), comparison()):
        store.add_query(q)
    yield app
    store.close()


def _post(client, qid, body, raw=False):
    data = body if raw else json.dumps(body)
    return client.post(f"/api/answer/{qid}", data=data, content_type="application/json")


def _snapshot(store: LabelStore):
    return [(a.seq, a.query_id, a.teacher, a.answer) for a in store.answers()], store.n_queries


BAD = [
    ("unknown id", "0123456789abcdef", {"labeller": "a", "answer": {"stars": 3}}, 404, "no query"),
    ("not hex", "../etc", {"labeller": "a", "answer": {"stars": 3}}, 404, ""),
    ("malformed JSON", "R", b'{"labeller": "a", "answer": {', 400, "malformed JSON"),
    ("not utf-8", "R", b"\xff\xfe", 400, "malformed JSON"),
    ("not an object", "R", [1, 2], 400, "must be an object with keys"),
    ("missing labeller", "R", {"answer": {"stars": 3}}, 400, "keys ['answer', 'labeller']"),
    ("empty labeller", "R", {"labeller": "", "answer": {"stars": 3}}, 400, "labeller must be"),
    ("odd labeller", "R", {"labeller": "<b>", "answer": {"stars": 3}}, 400, "labeller must be"),
    ("stars out of range", "R", {"labeller": "a", "answer": {"stars": 6}}, 422, "in [1, 5]"),
    ("stars not int", "R", {"labeller": "a", "answer": {"stars": 3.5}}, 422, "must be an int"),
    ("wrong kind", "R", {"labeller": "a", "answer": {"kind": "choice", "index": 0}}, 422,
     "is a rating query"),
    ("unknown field", "R", {"labeller": "a", "answer": {"stars": 3, "x": 1}}, 422, "unexpected"),
    ("index out of range", "C", {"labeller": "a", "answer": {"index": 3}}, 422, "in [0, 2]"),
    ("back not allowed", "C", {"labeller": "a", "answer": {"back": True}}, 422, "going back"),
    ("mu not a label", "P", {"labeller": "a", "answer": {"mu": 0.7}}, 422, "0.0"),
    ("text too long", "P", {"labeller": "a", "answer": {"mu": 1.0, "text": "x" * 101}}, 422,
     "at most 100 characters"),
    ("5 MB text", "P", {"labeller": "a", "answer": {"mu": 1.0, "text": "x" * 5_000_000}}, 413,
     "larger than the limit"),
]


@pytest.mark.parametrize("name,qid,body,status,message", BAD, ids=[b[0] for b in BAD])
def test_bad_requests_are_rejected_and_change_nothing(app, name, qid, body, status, message):
    store = app.config["LABEL_STORE"]
    ids = {"C": choice().query_id, "R": rating().query_id, "P": comparison().query_id}
    before = _snapshot(store)
    r = _post(_client(app), ids.get(qid, qid), body, raw=isinstance(body, bytes))
    assert r.status_code == status, r.get_data(as_text=True)
    assert message in r.get_json()["error"]
    assert _snapshot(store) == before


def test_answer_is_committed_before_ack_and_second_answer_conflicts(app, tmp_path):
    store = app.config["LABEL_STORE"]
    client = _client(app)
    qid = comparison().query_id
    r = _post(client, qid, {"labeller": "bob", "answer": {"mu": 0.5, "text": "same"}})
    assert r.status_code == 200
    seq = r.get_json()["seq"]
    with LabelStore(tmp_path / "labels.sqlite", create=False) as other:  # another connection
        assert [(a.seq, a.teacher, a.answer) for a in other.answers(query_id=qid)] == [
            (seq, "human:bob", ComparisonAnswer(0.5, text="same"))
        ]
    before = _snapshot(store)
    r = _post(client, qid, {"labeller": "carol", "answer": {"mu": 1.0}})
    assert r.status_code == 409 and "already answered" in r.get_json()["error"]
    assert _snapshot(store) == before
    page = client.get(f"/query/{qid}").get_data(as_text=True)
    assert "already answered" in page


def test_pages_and_navigation(app):
    client = _client(app)
    first = choice().query_id
    assert client.get("/").headers["Location"] == f"/query/{first}?token={TOKEN}"
    nxt = client.get("/api/next").get_json()
    assert nxt == {"query_id": first, "kind": "choice", "url": f"/query/{first}", "pending": 3}
    assert _post(client, first, {"labeller": "a", "answer": {"index": 2}}).status_code == 200
    assert client.get("/api/next").get_json()["query_id"] == rating().query_id
    assert client.get("/query/0123456789abcdef").status_code == 404
    js = client.get("/static/plotly.min.js")
    assert js.status_code == 200 and len(js.data) > 1_000_000  # the bundled plotly.js
    store = app.config["LABEL_STORE"]
    assert store.answers()[0].answer == ChoiceAnswer(2)
    r = client.get(f"/media/{rating().query_id}/rollout.webm")
    assert r.status_code == 200 and r.data[:4] == b"\x1a\x45\xdf\xa3"  # EBML (WebM) magic
    assert client.get(f"/media/{rating().query_id}/seg0.webm").status_code == 404


def test_markup_in_the_reason_is_stored_verbatim_and_shown_escaped(app):
    client = _client(app)
    text = '<script>alert("x")</script><img src=x onerror=alert(1)>'
    qid = comparison().query_id
    r = _post(client, qid, {"labeller": "a", "answer": {"mu": 0.0, "text": text}})
    assert r.status_code == 200
    assert app.config["LABEL_STORE"].latest_answer(qid).answer.text == text
    html = client.get("/history").get_data(as_text=True)
    escaped = "&lt;script&gt;alert(&#34;x&#34;)&lt;/script&gt;&lt;img src=x onerror=alert(1)&gt;"
    assert escaped in html
    assert "<img src=x" not in html and '<script>alert("x")' not in html


def test_rating_with_another_scale(app):
    from oracles import Rating

    store = app.config["LABEL_STORE"]
    q = Rating(rating().rollout, scale=(-2, 2))
    store.add_query(q)
    client = _client(app)
    page = client.get(f"/query/{q.query_id}").get_data(as_text=True)
    assert 'id="star-2"' in page and 'id="star2"' in page and 'id="star3"' not in page
    assert _post(client, q.query_id, {"labeller": "a", "answer": {"stars": 3}}).status_code == 422
    assert _post(client, q.query_id, {"labeller": "a", "answer": {"stars": -2}}).status_code == 200
    assert store.latest_answer(q.query_id).answer == RatingAnswer(-2)


def test_label_command_reports_a_taken_port(tmp_path, capsys):
    import socket

    from prefenvs.experiments.cli import main

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert main(["label", "--store", str(tmp_path / "l.sqlite"), "--port", str(port)]) == 2
    assert f"cannot serve on 127.0.0.1:{port}" in capsys.readouterr().err


def test_segment_choices_and_rankings_are_watched_as_clips(tmp_path):
    from _human_queries import segment_queries

    app = create_app(tmp_path / "labels.sqlite", token=TOKEN)
    store = app.config["LABEL_STORE"]
    rate, pick, order = segment_queries()
    reproductions = choice()
    for q in (rate, pick, order, reproductions):
        store.add_query(q)
    client = _client(app)
    for q, k in ((pick, 3), (order, 4)):
        page = client.get(f"/query/{q.query_id}").get_data(as_text=True)
        assert page.count("<video id=\"video") == k and "plot0" not in page
        assert "segment" in page and "line is the demonstration" not in page
        clip = client.get(f"/media/{q.query_id}/option{k - 1}.webm")
        assert clip.status_code == 200 and clip.mimetype == "video/webm"
        assert len(clip.get_data()) > 1000
        assert client.get(f"/media/{q.query_id}/option{k}.webm").status_code == 404
    page = client.get(f"/query/{reproductions.query_id}").get_data(as_text=True)
    assert "<video" not in page and 'id="plot0"' in page
    assert client.get(f"/media/{reproductions.query_id}/option0.webm").status_code == 404
    store.close()
