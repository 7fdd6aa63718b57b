"""The tables of docs/results.md are the committed CSVs' (tools/results_tables.py)."""

import pytest


@pytest.fixture
def tool(load_script):
    return load_script("tools/results_tables.py")


def test_the_results_page_matches_its_csvs(tool):
    assert tool.main(["--check"]) == 0, "run python tools/results_tables.py"


def test_a_changed_csv_makes_the_check_fail(tmp_path, monkeypatch, tool):
    page = tmp_path / "results.md"
    page.write_text("<!-- table: exploration -->\n| stale |\n<!-- /table -->\n")
    monkeypatch.setattr(tool, "PAGE", page)
    assert tool.main(["--check"]) == 1
    assert tool.main([]) == 0 and "| before issue 25 | 0.1 | variance |" in page.read_text()
    assert tool.main(["--check"]) == 0
