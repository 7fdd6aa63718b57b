"""docs/results/paper_values.csv quotes the seed papers: every quote is in its paper's text."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
VALUES = ROOT / "docs" / "results" / "paper_values.csv"
# The papers' texts live beside the repository, never in it (as the RAIL data: a CI clone
# may have no shared/ beside it).
PAPERS = ROOT.parent / "shared" / "papers"

with VALUES.open(newline="", encoding="utf-8") as fh:
    ROWS = list(csv.DictReader(fh))


def _normalized(text: str) -> str:
    return re.sub(r"\s+", " ", text).strip()


def test_the_file_has_its_columns_and_rows():
    assert ROWS and list(ROWS[0]) == ["paper", "where", "quantity", "value", "quote"]
    for row in ROWS:
        assert re.match(r"(000|001|003) \S", row["paper"]), row
        assert all(row.values()) and len(row["quote"]) <= 120, row


@pytest.mark.parametrize("row", ROWS, ids=[f"{r['paper'][:3]}-{r['value']}" for r in ROWS])
def test_each_quote_is_in_its_paper_and_holds_its_value(row):
    if not PAPERS.is_dir():
        pytest.skip(f"the seed papers' texts not found at {PAPERS}")
    (paper,) = PAPERS.glob(f"{row['paper'][:3]}_*.txt")
    assert _normalized(row["quote"]) in _normalized(paper.read_text(encoding="utf-8")), row
    assert row["value"] in row["quote"], row
