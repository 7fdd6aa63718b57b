"""Every generated table in the README and the docs agrees with its committed CSV."""

import importlib.util
from pathlib import Path

import pytest

TOOL = Path(__file__).resolve().parents[1] / "tools" / "doc_tables.py"
spec = importlib.util.spec_from_file_location("doc_tables", TOOL)
doc_tables = importlib.util.module_from_spec(spec)
spec.loader.exec_module(doc_tables)


def test_every_table_matches_its_csv():
    stale = [(doc, changed) for doc in doc_tables.documents()
             for changed in [doc_tables.regenerate(doc)[1]] if changed]
    assert not stale, ("tables disagree with their CSV (python tools/doc_tables.py rewrites "
                       f"them): {stale}")


def test_a_table_is_written_from_its_csv_and_a_change_is_caught(tmp_path):
    (tmp_path / "r.csv").write_text("kind,n,mean\ncomparison,20,0.81234\nrating,20,0.7\n")
    doc = tmp_path / "page.md"
    doc.write_text("Intro.\n\n<!-- table: r.csv digits=2 -->\n<!-- /table -->\n\nAfter.\n")
    text, changed = doc_tables.regenerate(doc)
    assert changed == ["r.csv"]
    assert ("<!-- table: r.csv digits=2 -->\n| kind | n | mean |\n|---|---|---|\n"
            "| comparison | 20 | 0.81 |\n| rating | 20 | 0.7 |\n<!-- /table -->") in text
    doc.write_text(text)
    assert doc_tables.regenerate(doc)[1] == []           # in sync
    (tmp_path / "r.csv").write_text("kind,n,mean\ncomparison,20,0.5\n")
    assert doc_tables.regenerate(doc)[1] == ["r.csv"]    # the data moved: the table is stale


def test_bad_tables_are_named(tmp_path):
    doc = tmp_path / "page.md"
    doc.write_text("<!-- table: missing.csv -->\n<!-- /table -->\n")
    with pytest.raises(FileNotFoundError, match="missing.csv does not exist"):
        doc_tables.regenerate(doc)
    (tmp_path / "bad.csv").write_text("a,b\n1\n")
    doc.write_text("<!-- table: bad.csv -->\n<!-- /table -->\n")
    with pytest.raises(ValueError, match=r"bad.csv:2 has 1 cells, the header 2"):
        doc_tables.regenerate(doc)
    (tmp_path / "ok.csv").write_text("a\n1\n")
    doc.write_text("<!-- table: ok.csv colour=red -->\n<!-- /table -->\n")
    with pytest.raises(ValueError, match="unknown table option"):
        doc_tables.regenerate(doc)
