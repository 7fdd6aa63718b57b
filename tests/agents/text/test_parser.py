"""The text parsers: held-out accuracy, rules, bad input, LLM backend against a fake server."""

from __future__ import annotations

import json
import logging
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest

from agents.common.text import (
    FeatureLexicon,
    FeedbackRecord,
    LLMParser,
    OfflineParser,
    explain_weights,
    features_for_env,
    get_parser,
    labels_from_records,
    objective_weights,
    omega_from_feedback,
    parse,
    parse_feedback,
)
from agents.common.text.evaluate import evaluate_parser, load_labelled

HELDOUT = Path(__file__).parent / "data" / "heldout_feedback.txt"
SOCIAL = features_for_env("prefenvs/SocialNav-v0")


def test_heldout_accuracy_per_field(capsys):
    data = load_labelled(HELDOUT)
    assert len(data) >= 200
    scores = evaluate_parser(OfflineParser(), data)
    with capsys.disabled():
        print("\nheld-out parser accuracy: " + ", ".join(
            f"{k}={v:.3f}" for k, v in scores.items() if not k.startswith("n_")))
    # floors a little under the measured values (0.92, 0.89, 1.00, 0.94, 0.87, 0.83, 0.81);
    # the rules were tuned on data/dev_feedback.txt only, never on this file
    assert scores["feature_recall"] >= 0.88
    assert scores["feature_precision"] >= 0.85
    assert scores["alternative"] >= 0.95
    assert scores["value"] >= 0.9
    assert scores["sentiment"] >= 0.82
    assert scores["preference"] >= 0.78
    assert scores["record_exact"] >= 0.75


def _one(text: str, features=SOCIAL) -> list[tuple]:
    recs = parse_feedback(text, features)
    return [(r.feature, r.alternative, r.sentiment, r.value) for r in recs]


def test_seed_example_comparatives_and_negation():
    recs = _one("B reached the star but A passed the human more safely and drove slower.")
    assert ("goal", 1) in [(f, a) for f, a, _, _ in recs]
    assert ("humans", 0, 1, "high") in recs
    assert ("speed", 0, 1, "low") in recs  # "drove slower": low speed, liked
    assert _one("B did not reach the goal, so A is better.") == [("goal", 1, -1, "low")]
    assert _one("B was faster than A, which I liked.") == [("speed", 1, 1, "high")]
    assert _one("I didn't like that A scraped the wall.") == [("walls", 0, -1, "low")]
    assert parse("I prefer the second one.", SOCIAL).preference == 1.0
    assert parse("They are about the same.", SOCIAL).preference == 0.5


def test_deterministic():
    text = "A was way too fast, B kept its distance from people."
    assert parse(text, SOCIAL) == parse(text, SOCIAL)


def test_bad_text_is_logged_not_raised(caplog):
    with caplog.at_level(logging.WARNING, logger="agents.common.text.offline"):
        out = parse("Der Roboter B fuhr viel zu schnell an den Menschen vorbei", SOCIAL)
    assert out.records == () and out.preference is None
    assert "English" in caplog.text
    none = parse("The weather was lovely on Tuesday and the coffee was fine.", SOCIAL)
    assert none.records == () and any("no known feature" in w for w in none.warnings)
    assert parse("", SOCIAL).records == ()
    assert parse_feedback("   ", SOCIAL) == []


def test_unknown_feature_names_get_their_own_words():
    recs = parse_feedback("B had much more battery left.", ("task", "battery"))
    assert [(r.feature, r.alternative, r.value) for r in recs] == [("battery", 1, "high")]


# ------------------------------------------------------------------ weights
def test_objective_weights_closed_form():
    feats = ("goal", "humans", "speed")
    recs = [
        FeedbackRecord("speed", 0, 1, "low"),  # liked slow: -1
        FeedbackRecord("humans", 1, 1, "high", intensity=1.5),  # +1.5
        FeedbackRecord("humans", 0, -1, "low"),  # disliked close: +1
        FeedbackRecord("walls", 0, -1, "low"),  # not a feature here: ignored
    ]
    np.testing.assert_allclose(objective_weights(recs, feats), np.array([0, 2.5, -1]) / 3.5)
    w = objective_weights(recs, feats, prior={"goal": 1.0}, prior_strength=2.0)
    np.testing.assert_allclose(w, np.array([2.0, 2.5, -1]) / 5.5)
    np.testing.assert_allclose(objective_weights([], feats), [1 / 3] * 3)
    with pytest.raises(ValueError, match="prior must have shape"):
        objective_weights(recs, feats, prior=[1.0])
    text = explain_weights(np.array([0.0, 2.5, -1]) / 3.5, feats)
    assert text.index("keeping away from people (71%)") < text.index("opposite of driving fast")
    assert "did not seem to care about goal" in text


def test_labels_from_records():
    recs = [
        FeedbackRecord("speed", 0, 1, "low"),  # A liked -> A preferred on speed
        FeedbackRecord("humans", 0, -1, "low"),  # A disliked -> B preferred
        FeedbackRecord("walls", 1, 1, "high"),
        FeedbackRecord("walls", 1, -1, "low"),  # one vote each way: tie
    ]
    assert labels_from_records(recs, ("goal", "humans", "speed", "walls")) == (
        None, 1.0, 0.0, 0.5)


# ------------------------------------------------------------------ LLM backend
class _Fake(BaseHTTPRequestHandler):
    reply: str = ""
    delay: float = 0.0
    seen: list = []

    def do_POST(self):  # noqa: N802 - http.server's name
        body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
        type(self).seen.append((self.path, dict(self.headers), body))
        time.sleep(type(self).delay)
        data = json.dumps({"choices": [{"message": {"content": type(self).reply}}]}).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)

    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def server():
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), _Fake)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/v1"
    httpd.shutdown()


def test_llm_backend_valid_reply(server):
    _Fake.delay, _Fake.seen = 0.0, []
    _Fake.reply = "```json\n" + json.dumps({"preference": 1, "records": [
        {"feature": "speed", "alternative": 0, "sentiment": -1, "value": "high"}]}) + "\n```"
    parser = LLMParser(server, model="tiny", api_key="k123", timeout=5)
    out = parser.parse("A was too fast.", SOCIAL)
    assert out.backend == "llm" and out.preference == 1.0
    assert [(r.feature, r.alternative, r.sentiment, r.value) for r in out.records] == [
        ("speed", 0, -1, "high")]
    path, headers, body = _Fake.seen[0]
    assert path == "/v1/chat/completions" and headers["Authorization"] == "Bearer k123"
    assert body["model"] == "tiny" and "speed" in body["messages"][0]["content"]


@pytest.mark.parametrize("reply, delay", [
    ("I think B is nicer!", 0.0),  # no JSON at all
    ('{"preference": 3, "records": []}', 0.0),  # outside the schema
    ('{"preference": 0, "records": [{"feature": "smell", "alternative": 0, "sentiment": 1, '
     '"value": "high"}]}', 0.0),  # unknown feature
    ('{"preference": 0, "records": []}', 2.0),  # too slow
])
def test_llm_backend_falls_back(server, reply, delay, caplog):
    _Fake.reply, _Fake.delay = reply, delay
    parser = LLMParser(server, timeout=0.5)
    with caplog.at_level(logging.WARNING, logger="agents.common.text.llm"):
        out = parser.parse("A drove slower, which I liked.", SOCIAL)
    assert out.backend == "offline (fallback)"
    assert [(r.feature, r.value) for r in out.records] == [("speed", "low")]
    assert "LLM parser failed" in caplog.text


def test_llm_backend_unreachable_and_config(monkeypatch):
    out = LLMParser("http://127.0.0.1:9", timeout=0.5).parse("B hugged the wall.", SOCIAL)
    assert out.backend == "offline (fallback)" and out.records[0].feature == "walls"
    monkeypatch.delenv("PREFENVS_LLM_URL", raising=False)
    assert isinstance(get_parser("auto"), OfflineParser)
    with pytest.raises(ValueError, match="base_url must be given"):
        get_parser("llm")
    monkeypatch.setenv("PREFENVS_LLM_URL", "http://127.0.0.1:9/v1")
    assert isinstance(get_parser("auto"), LLMParser)
    with pytest.raises(ValueError, match="backend must be"):
        get_parser("gpt")


def test_llm_weights_and_fallback(server):
    """LLM_weights: Ω_w from every text in one request; a bad reply gives the offline vote."""
    feats = ("speed", "walls", FeatureLexicon.from_name("fuel", "fuel burnt"))
    texts = ["A was too fast.", "B hugged the wall, bad."]
    _Fake.delay, _Fake.seen = 0.0, []
    _Fake.reply = json.dumps({"weights": {"speed": 3, "walls": 1, "fuel": 0}})
    parser = LLMParser(server, timeout=5)
    np.testing.assert_allclose(parser.weights(texts, feats), [0.75, 0.25, 0.0])
    assert parser.last_weights_backend == "llm"
    messages = _Fake.seen[0][2]["messages"]
    assert "fuel (fuel burnt)" in messages[0]["content"]
    assert "2. B hugged" in messages[1]["content"]
    _Fake.reply = json.dumps({"weights": {"speed": 1}})  # misses objectives: offline vote
    offline = omega_from_feedback([OfflineParser().parse(t, feats) for t in texts],
                                  ("speed", "walls", "fuel"))
    np.testing.assert_allclose(parser.weights(texts, feats), offline)
    assert parser.last_weights_backend == "offline (fallback)"
    # the vote by hand: speed -1 x high x 1.5 ("too"), walls -1 x low = +1, prior 1/3 each
    votes = np.abs([-1.5 + 1 / 3, 1 + 1 / 3, 1 / 3])
    np.testing.assert_allclose(offline, votes / votes.sum())


def test_parse_many_reads_every_text_as_parse_does():
    """The batched path (one nlp.pipe) gives the one-at-a-time results, empties included."""
    data = load_labelled(HELDOUT)[:60]
    texts = [d.text for d in data] + ["", "   "]
    features = data[0].features
    parser = OfflineParser()
    many = parser.parse_many(texts, features, batch_size=7)
    assert many == [parser.parse(t, features) for t in texts]
    assert many[-1].warnings == ("empty text",) and many[0].records
