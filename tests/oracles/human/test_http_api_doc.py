"""docs/labelling-api.md: its example runs against a live labelling server and prints what its
comments say, and it names every route and status code the page has."""

import re
import subprocess
import sys
from pathlib import Path

from oracles.human import create_app

ROOT = Path(__file__).resolve().parents[3]
PAGE = ROOT / "docs" / "labelling-api.md"


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", text, re.M | re.S)


def test_the_http_api_page_is_in_the_manual():
    index = (ROOT / "docs" / "index.md").read_text()
    assert re.search(r"^labelling-api$", index, re.M), "docs/index.md's toctree lacks the page"


def test_the_example_runs_against_a_live_server_and_prints_its_comments(tmp_path):
    (block,) = _python_blocks(PAGE.read_text())
    expected = [m.group(1).strip() for line in block.splitlines()
                if (m := re.search(r"\)\s+# (.+)$", line)) and line.lstrip().startswith("print(")]
    assert len(expected) == 4
    run = subprocess.run([sys.executable, "-c", block], cwd=tmp_path, capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stdout.splitlines() == expected


def test_the_page_names_every_route_and_status_code(tmp_path):
    text = PAGE.read_text()
    app = create_app(tmp_path / "labels.sqlite")
    try:
        for rule in app.url_map.iter_rules():
            if rule.endpoint == "static":
                continue
            path = re.sub(r"<(\w+:)?(\w+)>", r"<\2>", rule.rule)
            path = path.replace("<name>.webm", "<clip>.webm")
            for method in rule.methods - {"HEAD", "OPTIONS"}:
                if rule.rule != "/static/plotly.min.js":
                    assert f"`{method} {path}`" in text, f"{method} {path} is not documented"
    finally:
        app.config["LABEL_STORE"].close()
    for code in (200, 400, 403, 404, 405, 408, 409, 413, 415, 422, 503):
        assert f"| {code} |" in text, f"status {code} is not documented"
    assert "X-Prefenvs-Token" in text and '{"labeller": str, "answer": {fields}}' in text
