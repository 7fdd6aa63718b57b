"""Result tables in the docs are generated from committed CSV files; this writes or checks them.

A Markdown file (the README or a page under ``docs/``) marks a generated table with a pair of
comments around it; the path is relative to the Markdown file::

    <!-- table: results/cup_and_ball/study2.csv -->
    | condition | first hit | ...
    |---|---|...
    <!-- /table -->

Optional ``digits=N`` in the opening comment rounds every cell that is a plain decimal number
to N significant digits (``<!-- table: x.csv digits=3 -->``); other cells are printed as they
are in the CSV. The CSV's header row is the table's header.

Usage::

    python tools/doc_tables.py            # rewrite every marked table from its CSV
    python tools/doc_tables.py --check    # exit 1 and name each table that disagrees

``tests/test_doc_tables.py`` runs the check, so a table and its data cannot drift apart.
"""

from __future__ import annotations

import argparse
import csv
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MARKER = re.compile(r"^<!-- table: (?P<path>\S+\.csv)(?P<options>(?: \w+=\S+)*) -->\n"
                    r"(?P<body>.*?)^<!-- /table -->$", re.S | re.M)
NUMBER = re.compile(r"^-?\d+(\.\d+)?([eE][-+]?\d+)?$")


def documents(root: Path = ROOT) -> list[Path]:
    """The README and every page under ``docs/`` (generated pages excluded)."""
    docs = sorted(p for p in (root / "docs").rglob("*.md")
                  if "_generated" not in p.parts and "_build" not in p.parts)
    return [root / "README.md", *docs]


def _cell(text: str, digits: int | None) -> str:
    if digits is not None and NUMBER.match(text) and ("." in text or "e" in text.lower()):
        return f"{float(text):.{digits}g}"
    return text


def render(csv_path: Path, digits: int | None = None) -> str:
    """The Markdown table of a CSV file (header, separator, one line per row)."""
    with csv_path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{csv_path} is empty: a table needs at least a header row")
    width = len(rows[0])
    lines = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * width]
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != width:
            raise ValueError(f"{csv_path}:{i} has {len(row)} cells, the header {width}")
        lines.append("| " + " | ".join(_cell(c, digits) for c in row) + " |")
    return "\n".join(lines) + "\n"


def _options(text: str) -> int | None:
    options = dict(item.split("=", 1) for item in text.split())
    unknown = set(options) - {"digits"}
    if unknown:
        raise ValueError(f"unknown table option(s) {sorted(unknown)}; known: digits")
    return int(options["digits"]) if "digits" in options else None


def regenerate(doc: Path) -> tuple[str, list[str]]:
    """The document with every marked table regenerated, and the CSV paths that changed."""
    text = doc.read_text(encoding="utf-8")
    changed: list[str] = []

    def replace(m: re.Match[str]) -> str:
        csv_path = (doc.parent / m.group("path")).resolve()
        if not csv_path.is_file():
            raise FileNotFoundError(f"{doc}: the table's data {m.group('path')} does not exist")
        table = render(csv_path, _options(m.group("options")))
        if table != m.group("body"):
            changed.append(m.group("path"))
        return m.group(0).replace(m.group("body"), table, 1) if m.group("body") else (
            m.group(0).replace("-->\n", "-->\n" + table, 1))

    return MARKER.sub(replace, text), changed


def main(argv: list[str] | None = None) -> int:
    """Rewrite (or with ``--check`` only compare) every marked table; the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="change nothing; exit 1 if a table disagrees with its CSV")
    args = parser.parse_args(argv)
    stale = []
    for doc in documents():
        new, changed = regenerate(doc)
        if changed and not args.check:
            doc.write_text(new, encoding="utf-8")
        stale += [f"{doc.relative_to(ROOT)}: {path}" for path in changed]
    for line in stale:
        print(("stale table " if args.check else "regenerated ") + line)
    return 1 if (stale and args.check) else 0


if __name__ == "__main__":
    sys.exit(main())
