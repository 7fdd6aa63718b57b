"""The tables of docs/results.md are the committed CSVs' (tools/results_tables.py)."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("results_tables",
                                                  ROOT / "tools" / "results_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_results_page_matches_its_csvs():
    tool = _tool()
    assert tool.main(["--check"]) == 0, "run python tools/results_tables.py"


def test_a_changed_csv_makes_the_check_fail(tmp_path, monkeypatch):
    tool = _tool()
    page = tmp_path / "results.md"
    page.write_text("<!-- table: exploration -->\n| stale |\n<!-- /table -->\n")
    monkeypatch.setattr(tool, "PAGE", page)
    assert tool.main(["--check"]) == 1
    assert tool.main([]) == 0 and "| before issue 25 | 0.1 | variance |" in page.read_text()
    assert tool.main(["--check"]) == 0
