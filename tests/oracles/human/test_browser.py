"""End to end in real headless Chromium: a learner asks each query kind, the browser answers."""

import json
import os
import shutil
import tempfile
from pathlib import Path

import pytest
from _human_procs import start_learner
from _human_queries import session
from selenium import webdriver
from selenium.common.exceptions import (
    JavascriptException,
    NoAlertPresentException,
    StaleElementReferenceException,
)
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support.ui import WebDriverWait

from oracles import ChoiceAnswer, ComparisonAnswer, LabelStore, RatingAnswer
from oracles.serialization import canonical_json

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
FLAGS = (
    "--headless --no-sandbox --disable-gpu --disable-background-networking --disable-quic "
    "--no-first-run --disable-component-update --disable-sync --enable-unsafe-swiftshader "
    "--window-size=1400,1000"
).split()
REASON = '<script>window.__pwned = 1; alert("x")</script> too close to <b>the wall</b>'


@pytest.fixture(scope="module")
def browser():
    # No skip: CI installs Chromium through `make test`; a missing browser must fail loudly.
    if not (os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)):
        pytest.fail(
            f"the browser tests need {CHROMIUM} and {CHROMEDRIVER}: run `make test` (it "
            "installs Debian's chromium and chromium-driver) or "
            "`apt-get install -y chromium chromium-driver`"
        )
    profile = tempfile.mkdtemp(prefix="prefenvs-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in [*FLAGS, f"--user-data-dir={profile}"]:
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.set_page_load_timeout(30)
    yield driver
    driver.quit()
    shutil.rmtree(profile, ignore_errors=True)


def _screenshot(driver, tmp_path: Path, name: str) -> None:
    driver.save_screenshot(str(tmp_path / f"{name}.png"))
    target = os.environ.get("PREFENVS_SCREENSHOTS")  # set to refresh the README's images
    if target:
        Path(target).mkdir(parents=True, exist_ok=True)
        shutil.copy(tmp_path / f"{name}.png", Path(target) / f"labelling-{name}.png")


def _wait_page(driver, kind: str, previous: str | None) -> str:
    """Wait until the page shows a new query of ``kind``; return its id."""

    def ready(d):
        got_kind, qid = d.execute_script(
            "return [document.readyState === 'complete' && document.body.dataset.kind,"
            "        window.QUERY_ID || null]"
        )
        return qid if got_kind == kind and qid != previous else False

    # The page navigates by itself (next query, waiting page): retry through those moments.
    wait = WebDriverWait(
        driver, 30, poll_frequency=0.1,
        ignored_exceptions=(StaleElementReferenceException, JavascriptException),
    )
    return wait.until(ready)


def _wait_video(driver, vid: str) -> None:
    WebDriverWait(driver, 20, poll_frequency=0.1).until(
        lambda d: d.execute_script(f"return document.getElementById('{vid}').readyState >= 2")
    )


def test_learner_receives_exactly_the_clicked_answers(server, browser, tmp_path):
    store, port, procs = server
    learner = start_learner(store, "web")
    queries = session()
    try:
        browser.get(procs[0].url)  # the printed URL, with the server's token
        box = browser.find_element(By.ID, "labeller")
        box.clear()
        box.send_keys("alice")

        # 1. broad choice: preview option 3 with the mouse, then option 2 by key; choose by Enter.
        qid = _wait_page(browser, "choice", None)
        assert qid == queries[0].query_id
        assert browser.find_element(By.ID, "screen").text.startswith("Broad screen")
        assert not browser.find_elements(By.ID, "back")
        browser.find_element(By.ID, "preview2").click()
        browser.find_element(By.TAG_NAME, "body").send_keys("2")
        assert "previewed" in browser.find_element(By.ID, "option1").get_attribute("class")
        # plotly.js (served offline from the package) drew option 2 and the demonstration in 3-D
        assert browser.execute_script(
            "const p = document.getElementById('preview-plot');"
            "return [p._fullData.map((t) => t.type + ':' + t.name).join(','),"
            "        p.querySelectorAll('canvas').length > 0]"
        ) == ["scatter3d:demonstration,scatter3d:option 2", True]
        _screenshot(browser, tmp_path, "choice")
        browser.find_element(By.TAG_NAME, "body").send_keys(Keys.ENTER)

        # 2. refined choice with back: answer "back" by key.
        qid = _wait_page(browser, "choice", qid)
        assert qid == queries[1].query_id
        assert browser.find_element(By.ID, "screen").text.startswith("Refined screen")
        assert browser.find_element(By.ID, "labeller").get_attribute("value") == "alice"
        browser.find_element(By.ID, "preview0").click()
        _screenshot(browser, tmp_path, "choice-refined")
        browser.find_element(By.TAG_NAME, "body").send_keys("b")

        # 3. rating: replay, click 2 stars, change to 4 by key, confirm with the button.
        qid = _wait_page(browser, "rating", qid)
        _wait_video(browser, "video")
        browser.find_element(By.ID, "replay").click()
        browser.find_element(By.ID, "star2").click()
        browser.find_element(By.TAG_NAME, "body").send_keys("4")
        assert browser.find_element(By.ID, "picked").text == "4 stars"
        _screenshot(browser, tmp_path, "rating")
        browser.find_element(By.ID, "confirm").click()

        # 4. comparison: both clips load, a reason with markup, per-objective label, "right".
        qid = _wait_page(browser, "comparison", qid)
        _wait_video(browser, "video0")
        _wait_video(browser, "video1")
        browser.find_element(By.ID, "reason").send_keys(REASON)
        browser.find_element(By.CSS_SELECTOR, "#po1 option[value='0']").click()
        _screenshot(browser, tmp_path, "comparison")
        browser.find_element(By.ID, "right").click()
        # With nothing open any more, the page goes to the waiting page by itself.
        WebDriverWait(browser, 30, poll_frequency=0.1).until(
            lambda d: d.execute_script(
                "const w = document.getElementById('waiting'); return w && w.textContent"
            ) == "No open queries"
        )

        out, err = learner.communicate(timeout=30)
    finally:
        if learner.poll() is None:
            learner.kill()
    assert learner.returncode == 0, err
    lines = [line for line in out.splitlines() if line.startswith("ANSWER")]
    got = [json.loads(line.split(" ", 2)[2]) for line in lines]
    expected = [
        ChoiceAnswer(1),
        ChoiceAnswer(None, back=True),
        RatingAnswer(4),
        ComparisonAnswer(1.0, text=REASON, per_objective=(None, 0.0)),
    ]
    assert got == [json.loads(canonical_json(a.to_payload())) for a in expected]
    assert "waiting for a person to answer choice query" in err

    with LabelStore(store, create=False) as db:
        rows = db.answers()
    assert [r.answer for r in rows] == expected
    assert {r.teacher for r in rows} == {"human:alice"}
    assert [r.query_id for r in rows] == [q.query_id for q in queries]

    # The reason comes back as text on the history page, and its script never ran.
    browser.get(f"http://127.0.0.1:{port}/history?token={procs[0].token}")
    cells = browser.find_elements(By.CSS_SELECTOR, "#history td.reason")
    assert cells[-1].text == REASON
    assert browser.execute_script("return window.__pwned === undefined")
    with pytest.raises(NoAlertPresentException):
        browser.switch_to.alert.text  # noqa: B018


ATTACK = """<!doctype html><html><body><script>
const target = %(target)s;
const body = JSON.stringify({labeller: "attacker", answer: {stars: 5}});
const attempts = [
  // the issue's forgery: a simple no-cors request, which needs no preflight
  fetch(target, {method: "POST", mode: "no-cors", headers: {"Content-Type": "text/plain"}, body}),
  // as if the token had leaked: a CORS request with it and JSON (needs a preflight)
  fetch(target, {method: "POST", headers: {"Content-Type": "application/json",
                                           "X-Prefenvs-Token": %(token)s}, body}),
  // a plain form post in a hidden frame
  new Promise((done) => {
    const f = document.createElement("iframe"); f.name = "sink"; f.onload = done;
    document.body.appendChild(f);
    const form = document.createElement("form");
    form.method = "POST"; form.action = target; form.target = "sink";
    form.enctype = "text/plain";
    const i = document.createElement("input"); i.name = body; i.value = "";
    form.appendChild(i); document.body.appendChild(form); form.submit();
  }),
];
Promise.allSettled(attempts).then((r) => {
  document.title = "done " + r.map((x) => x.status).join(",");
});
</script></body></html>"""


def test_a_page_on_another_port_cannot_answer(server, browser, tmp_path):
    """CSRF in the real browser: another origin's page tries to post an answer three ways."""
    import functools
    import http.server
    import threading

    from _human_queries import rating

    store, port, procs = server
    with LabelStore(store) as db:
        db.add_query(rating())
    target = f"http://127.0.0.1:{port}/api/answer/{rating().query_id}"
    site = tmp_path / "evil"
    site.mkdir()
    (site / "index.html").write_text(
        ATTACK % {"target": json.dumps(target), "token": json.dumps(procs[0].token)}
    )
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(site))
    evil = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=evil.serve_forever, daemon=True).start()
    try:
        browser.get(f"http://127.0.0.1:{evil.server_address[1]}/index.html")
        WebDriverWait(browser, 30, poll_frequency=0.1).until(
            lambda d: d.title.startswith("done")
        )
        # the no-cors request is sent (its response is opaque), the CORS one fails its preflight
        assert browser.title == "done fulfilled,rejected,fulfilled"
    finally:
        evil.shutdown()
        evil.server_close()
    with LabelStore(store, create=False) as db:
        assert len(db) == 0 and [q.query_id for q in db.pending()] == [rating().query_id]


def test_ranking_screen_orders_by_keys_with_the_choice_views(browser, tmp_path):
    from oracles import Ranking, RankingAnswer
    from oracles.human.app import serve

    base = session()[0]
    query = Ranking(options=base.options, complete=True, ties=True, context=base.context)
    server = serve(tmp_path / "labels.sqlite", port=0)
    try:
        server.store.add_query(query)
        browser.get(server.url + "&labeller=bob")
        qid = _wait_page(browser, "ranking", None)
        assert qid == query.query_id
        # the same 3-D views as the choice screen: one plot per option, the preview on 'p'
        body = browser.find_element(By.TAG_NAME, "body")
        body.send_keys("p", "2")
        assert browser.execute_script(
            "const p = document.getElementById('preview-plot');"
            "return p._fullData.map((t) => t.type + ':' + t.name).join(',')"
        ) == "scatter3d:demonstration,scatter3d:option 2"
        # objective bars: the preference coordinate as the bar, the raw value on hover
        row = browser.find_element(By.CSS_SELECTOR, "#option1 table.objectives tr")
        assert row.get_attribute("title") == "SSE = 0.2"
        assert row.find_element(By.CSS_SELECTOR, ".fill").get_attribute("style") == "width: 50%;"
        # 3 first, then 1 tied with it, a wrong extra 3 refused, undo and redo, then 2
        body.send_keys("3", "=", "1", "3")
        assert "ranked already" in browser.find_element(By.ID, "error").text
        assert not browser.find_element(By.ID, "submit").is_enabled()
        body.send_keys(Keys.BACKSPACE, "=", "1", "2")
        assert json.loads(browser.execute_script("return document.body.dataset.order")) == [
            [2, 0], [1]]
        assert browser.find_element(By.ID, "order").text.splitlines() == [
            "option 3 = option 1", "option 2"]
        _screenshot(browser, tmp_path, "ranking")
        body.send_keys(Keys.ENTER)
        WebDriverWait(browser, 30, poll_frequency=0.1).until(
            lambda d: server.store.answers(query_id=qid, limit=1))
        stored = server.store.answers(query_id=qid)[0]
    finally:
        server.shutdown()
    assert stored.answer == RankingAnswer(tiers=[[2, 0], [1]])
    assert stored.teacher == "human:bob"


def test_segment_rating_choice_and_ranking_are_watched_and_answered(browser, tmp_path):
    from _human_queries import segment_queries

    from oracles import Choice, RankingAnswer, Rating
    from oracles.human.app import serve

    queries = segment_queries()
    server = serve(tmp_path / "labels.sqlite", port=0)
    try:
        for q in queries:
            server.store.add_query(q)
        browser.get(server.url + "&labeller=dana")
        previous = None
        for q in queries:
            kind = q.kind
            previous = qid = _wait_page(browser, kind, previous)
            assert qid == q.query_id
            body = browser.find_element(By.TAG_NAME, "body")
            if isinstance(q, Rating):  # one clip, 1-4 stars
                _wait_video(browser, "video")
                body.send_keys("2", Keys.ENTER)
            elif isinstance(q, Choice):  # one clip per segment; previewing one replays it
                for i in range(3):
                    _wait_video(browser, f"video{i}")
                assert not browser.find_elements(By.ID, "preview-plot")
                browser.find_element(By.ID, "preview2").click()
                assert "previewed" in browser.find_element(By.ID, "option2").get_attribute(
                    "class")
                _screenshot(browser, tmp_path, "segment-choice")
                body.send_keys(Keys.ENTER)
            else:  # rank 4 segments by keys
                for i in range(4):
                    _wait_video(browser, f"video{i}")
                body.send_keys("4", "1", "3")
                assert not browser.find_element(By.ID, "submit").is_enabled()  # complete only
                body.send_keys("2")
                _screenshot(browser, tmp_path, "segment-ranking")
                body.send_keys(Keys.ENTER)
            WebDriverWait(browser, 30, poll_frequency=0.1).until(
                lambda d, qid=qid: server.store.answers(query_id=qid, limit=1))
        answers = [server.store.answers(query_id=q.query_id)[0] for q in queries]
    finally:
        server.shutdown()
    assert [a.answer for a in answers] == [RatingAnswer(2), ChoiceAnswer(2),
                                           RankingAnswer(tiers=[[3], [0], [2], [1]])]
    assert {a.teacher for a in answers} == {"human:dana"}


def test_ranking_page_shows_options_above_the_fold_and_where_the_id_goes(browser, tmp_path):
    """At 1400x960 a person sees the first options at once, and a page without an id says
    where to type it; the 3-D plots name their axes."""
    from oracles import Option, Ranking
    from oracles.human.app import serve

    base = session()[0]
    twin = Option(base.options[0].trajectory.copy(), base.options[0].objectives.copy(),
                  preference=base.options[0].preference)
    query = Ranking(options=(*base.options, twin, base.options[2]), complete=True, ties=True,
                    context=base.context)
    server = serve(tmp_path / "labels.sqlite", port=0)
    browser.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
        "width": 1400, "height": 960, "deviceScaleFactor": 1, "mobile": False})
    try:
        server.store.add_query(query)
        browser.get(server.url)
        browser.execute_script("localStorage.removeItem('prefenvs-labeller')")
        browser.get(server.url)  # no &labeller=: the page asks for one
        _wait_page(browser, "ranking", None)
        WebDriverWait(browser, 30, poll_frequency=0.1).until(
            lambda d: d.execute_script("return !!document.getElementById('plot0')._fullLayout"))
        hint = browser.find_element(By.ID, "labeller-hint")
        assert hint.is_displayed() and "top right" in hint.text
        _screenshot(browser, tmp_path, "ranking-first-view")
        height = browser.execute_script("return window.innerHeight")
        assert height == 960
        bottom = browser.execute_script(
            "return document.getElementById('plot0').getBoundingClientRect().bottom")
        assert bottom <= height, f"option 1's plot ends at {bottom}px, below the fold"
        assert browser.find_element(By.ID, "equal-notice").text.startswith(
            "Options 1 and 4 are the same reproduction")
        assert browser.execute_script(
            "const s = document.getElementById('plot0')._fullLayout.scene;"
            "return [s.xaxis.title.text, s.yaxis.title.text, s.zaxis.title.text]"
        ) == ["x [m]", "y [m]", "z [m]"]
        box = browser.find_element(By.ID, "labeller")
        box.send_keys("erin")
        assert not hint.is_displayed()
    finally:
        browser.execute_cdp_cmd("Emulation.clearDeviceMetricsOverride", {})
        server.shutdown()
