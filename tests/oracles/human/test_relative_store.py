"""`prefenvs label --store <relative path>` from another folder: the clips it writes are the
clips it serves (they were written beside the store but looked up under the package, so every
clip was a 500 and the page showed black boxes)."""

import os
import subprocess

from _human_procs import PYTHON, REPO, free_port, wait_for_port
from _human_queries import segment_queries
from test_browser import _wait_page, _wait_video, browser  # noqa: F401  (the fixture)

from oracles import LabelStore


def test_a_relative_store_serves_its_clips_to_the_browser(browser, tmp_path):  # noqa: F811
    (tmp_path / "s1").mkdir()
    rating = segment_queries()[0]
    with LabelStore(tmp_path / "s1" / "labels.sqlite") as store:
        store.add_query(rating)
    port = free_port()
    proc = subprocess.Popen(
        [PYTHON, "-m", "prefenvs.experiments.cli", "label", "--store", "s1/labels.sqlite",
         "--port", str(port)],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    try:
        url = proc.stdout.readline().split()[2]
        wait_for_port(port)
        browser.get(url)
        assert _wait_page(browser, "rating", None) == rating.query_id
        _wait_video(browser, "video")  # the clip loaded: readyState >= HAVE_CURRENT_DATA
        assert browser.execute_script("return document.getElementById('video').error") is None
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    clips = list((tmp_path / "s1").rglob("*.webm"))
    assert clips and all(c.stat().st_size > 0 for c in clips)  # written beside the store
