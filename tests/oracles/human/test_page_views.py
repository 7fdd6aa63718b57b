"""What the labelling page tells a person: who they are, which options are equal, the axes."""

import io
import json
import re
from urllib.parse import parse_qs, urlsplit

import pytest
from _human_queries import choice

from oracles import Option, Ranking
from oracles.human import create_app
from oracles.human.app import serve
from oracles.human.web import WebTeacher


def _page(app, qid):
    client = app.test_client()
    return client.get(f"/query/{qid}?token={app.config['LABEL_TOKEN']}").get_data(as_text=True)


def test_the_printed_url_names_the_labeller_when_one_is_set(tmp_path):
    with serve(tmp_path / "a.sqlite", port=0, labeller="alice") as server:
        args = parse_qs(urlsplit(server.url).query)
        assert args == {"token": [server.token], "labeller": ["alice"]}
    with serve(tmp_path / "b.sqlite", port=0) as server:
        assert parse_qs(urlsplit(server.url).query) == {"token": [server.token]}
    out = io.StringIO()
    teacher = WebTeacher(tmp_path / "c.sqlite", serve=True, port=0, labeller="bob", stream=out)
    try:
        assert teacher.url.endswith("&labeller=bob") and teacher.url in out.getvalue()
    finally:
        teacher.close()
    with pytest.raises(ValueError, match="labeller must be"):
        WebTeacher(tmp_path / "d.sqlite", serve=True, port=0, labeller="<b>")


def test_the_page_says_where_the_labeller_id_goes(tmp_path):
    app = create_app(tmp_path / "labels.sqlite")
    q = choice()
    app.config["LABEL_STORE"].add_query(q)
    html = _page(app, q.query_id)
    hint = re.search(r'<p id="labeller-hint"[^>]*>(.*?)</p>', html, re.S)
    assert hint and "type your labeller id" in hint.group(1) and "top right" in hint.group(1)
    assert 'placeholder="type your id here"' in html
    app.config["LABEL_STORE"].close()


def _ranking_with_a_repeat() -> Ranking:
    base = choice()
    twin = Option(base.options[1].trajectory.copy(), base.options[1].objectives.copy(),
                  preference=base.options[1].preference)
    return Ranking(options=(*base.options, twin), complete=True, ties=True,
                   context=base.context)


def test_equal_options_are_said_to_be_equal(tmp_path):
    app = create_app(tmp_path / "labels.sqlite")
    store = app.config["LABEL_STORE"]
    q, plain = _ranking_with_a_repeat(), choice()
    store.add_query(q)
    store.add_query(plain)
    html = _page(app, q.query_id)
    notice = re.search(r'<div class="notice" id="equal-notice">(.*?)</div>', html, re.S)
    assert notice, "no notice of the equal options"
    text = " ".join(re.sub(r"<[^>]+>", "", notice.group(1)).split())
    assert text.startswith("Options 2 and 4 are the same reproduction") and "tie them" in text
    assert "equal-notice" not in _page(app, plain.query_id)
    store.close()


def test_ranking_page_shows_the_options_before_the_ranking_and_names_3d_axes(tmp_path):
    app = create_app(tmp_path / "labels.sqlite")
    q = _ranking_with_a_repeat()
    app.config["LABEL_STORE"].add_query(q)
    html = _page(app, q.query_id)
    assert html.index('id="option0"') < html.index("Your ranking") < html.index('id="order"')
    data = json.loads(re.search(r"const DATA = (\{.*?\});\n", html).group(1))
    assert data["axes"] == ["x [m]", "y [m]", "z [m]"]
    app.config["LABEL_STORE"].close()


def test_label_command_refuses_a_bad_labeller_before_serving(tmp_path, capsys):
    from prefenvs.experiments.cli import main

    store = tmp_path / "labels.sqlite"
    assert main(["label", "--store", str(store), "--port", "0", "--labeller", "a b"]) == 2
    err = capsys.readouterr().err
    assert "--labeller must be 1-64 letters" in err and not store.exists()


def test_label_command_prints_the_url_with_the_labeller(tmp_path):
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "prefenvs.experiments.cli", "label", "--store",
         str(tmp_path / "labels.sqlite"), "--port", "0", "--labeller", "ana"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        line = proc.stdout.readline()
    finally:
        proc.terminate()
        proc.wait(timeout=30)
        proc.stdout.close()
    url = line.split()[2]
    assert line.startswith("labelling page: http://127.0.0.1:")
    assert parse_qs(urlsplit(url).query)["labeller"] == ["ana"]
