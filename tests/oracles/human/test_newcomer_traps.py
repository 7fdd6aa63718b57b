"""What a newcomer tripped on (issue 38): -0.0, DELETE's status, the terminal, --store."""

import io
import json

import pytest
from _human_queries import comparison, rating

from oracles import ComparisonAnswer, LabelStore, RatingAnswer
from oracles.human import create_app
from oracles.labels.jsonl import LabelRecord, import_labels

TOKEN = "test-token-0123456789"


@pytest.fixture
def app(tmp_path):
    app = create_app(tmp_path / "labels.sqlite", token=TOKEN)
    app.config["LABEL_STORE"].add_query(rating())
    yield app
    app.config["LABEL_STORE"].close()


def _client(app):
    client = app.test_client()
    client.environ_base["HTTP_X_PREFENVS_TOKEN"] = TOKEN
    return client


def test_minus_zero_is_the_same_answer_as_zero(tmp_path):
    assert ComparisonAnswer(-0.0).to_payload() == ComparisonAnswer(0.0).to_payload()
    assert json.dumps(ComparisonAnswer(-0.0, per_objective=(-0.0,)).to_payload()["mu"]) == "0.0"
    q = comparison()
    store = tmp_path / "labels.sqlite"
    with LabelStore(store) as db:
        db.record_answer(q, ComparisonAnswer(0.0), "human:alice", created=1_700_000_000.0)
    line = LabelRecord(1, "human:alice", 1_700_000_000.0, q, ComparisonAnswer(0.0)).to_line()
    minus = line.replace('"mu":0.0', '"mu":-0.0')
    assert minus != line
    assert import_labels(io.StringIO(minus), store) == (0, 1)  # a duplicate, not a contradiction


@pytest.mark.parametrize("method", ["DELETE", "PUT", "PATCH"])
def test_a_method_the_answer_route_lacks_is_405(app, method):
    qid = rating().query_id
    r = _client(app).open(f"/api/answer/{qid}", method=method)
    assert r.status_code == 405, r.get_data(as_text=True)
    assert "POST" in r.headers["Allow"]
    assert "not allowed" in r.get_json()["error"]
    r = app.test_client().open(f"/api/answer/{qid}", method=method)  # no token: still refused
    assert r.status_code == 403
    r = _client(app).post(f"/api/answer/{qid}", data="{}", content_type="text/plain")
    assert r.status_code == 415  # a POST that is not JSON stays 415
    assert len(app.config["LABEL_STORE"]) == 0
    ok = _client(app).post(f"/api/answer/{qid}", json={"labeller": "a", "answer": {"stars": 3}})
    assert ok.status_code == 200
    assert app.config["LABEL_STORE"].answers()[0].answer == RatingAnswer(3)


def test_the_terminal_names_and_normalizes_objectives_as_the_page_does(tmp_path):
    from _human_queries import choice

    from oracles import ChoiceAnswer
    from oracles.human import TerminalTeacher

    out = io.StringIO()
    teacher = TerminalTeacher(input=io.StringIO("2\n"), output=out, open_media=None)
    query = choice()
    assert teacher.choose(query) == ChoiceAnswer(1)
    text = out.getvalue()
    # option i: objectives (0.1 (i+1), 0.3 - 0.05 i, 2 + i), preference (i/2, 1 - i/2, 0.5)
    assert "[1] SSE 0.00 (0.1), angular 1.00 (0.3), jerk 0.50 (2)\n" in text
    assert "[3] SSE 1.00 (0.3), angular 0.00 (0.2), jerk 0.50 (4)\n" in text
    assert "0 = the best option on the front, 1 = the worst" in text
    # the page shows the same names and fractions
    app = create_app(tmp_path / "page.sqlite", token=TOKEN)
    app.config["LABEL_STORE"].add_query(query)
    html = _client(app).get(f"/query/{query.query_id}").get_data(as_text=True)
    app.config["LABEL_STORE"].close()
    for name, frac in (("SSE", "0.00"), ("angular", "1.00"), ("jerk", "0.50")):
        assert f"<td>{name}</td>" in html and f'<td class="frac">{frac}</td>' in html


def test_label_on_a_study_folder_lists_the_per_run_stores_instead_of_serving_nothing(
        tmp_path, capsys):
    from prefenvs.experiments.cli import main

    study = tmp_path / "runs" / "cup"
    for run in ("preference_0", "rating_1"):
        (study / "runs" / run).mkdir(parents=True)
        LabelStore(study / "runs" / run / "labels.sqlite").close()
    assert main(["label", "--store", str(study / "labels.sqlite"), "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert "created new store" not in err and not (study / "labels.sqlite").exists()
    assert "2 store(s) below" in err and "serve one of them with --store" in err
    assert str(study / "runs" / "preference_0" / "labels.sqlite") in err
    assert str(study / "runs" / "rating_1" / "labels.sqlite") in err


def test_label_and_labels_import_agree_on_a_missing_folder(tmp_path, capsys):
    from prefenvs.experiments.cli import main

    src = tmp_path / "in.jsonl"
    src.write_text(LabelRecord(1, "human:a", 1.0, rating(), RatingAnswer(3)).to_line() + "\n")
    missing = tmp_path / "typo" / "labels.sqlite"
    assert main(["labels", "import", str(src), "--store", str(missing)]) == 2
    import_err = capsys.readouterr().err
    assert main(["label", "--store", str(missing), "--port", "0"]) == 2
    label_err = capsys.readouterr().err
    for err in (import_err, label_err):
        assert f"its folder {missing.parent} does not exist" in err
    assert not missing.parent.exists()
