"""Every decimal number in the docs' prose traces to a data file its section names, or is in
the ledger of untraced numbers (tools/prose_numbers.py), and the ledger only shrinks."""

import importlib.util
import sys
from pathlib import Path

TOOL = Path(__file__).resolve().parents[1] / "tools" / "prose_numbers.py"
spec = importlib.util.spec_from_file_location("prose_numbers", TOOL)
prose_numbers = importlib.util.module_from_spec(spec)
sys.modules["prose_numbers"] = prose_numbers  # its dataclass looks its module up
spec.loader.exec_module(prose_numbers)


def test_the_pages_and_the_ledger_of_untraced_numbers_agree():
    diff = prose_numbers.differences(prose_numbers.ledger_rows(prose_numbers.scan()))
    assert not diff, "\n".join(diff)


def test_every_number_of_the_docs_traces_to_data():
    """The ledger is empty: a number without data behind it fails here, listed or not."""
    untraced = [f"{n.page} [{n.section}]: {n.text}" for n in prose_numbers.scan()
                if not n.traced]
    assert not untraced, "untraced numbers (name their data or remove them):\n" + "\n".join(
        untraced)


def _site(tmp_path: Path, page: str) -> Path:
    (tmp_path / "docs" / "results" / "run").mkdir(parents=True)
    (tmp_path / "docs" / "results" / "run" / "tests.csv").write_text(
        "condition,mean_diff\nmosaic,-0.08734\npreference,0.5\n")
    (tmp_path / "README.md").write_text("# Project\n\nNothing measured here.\n")
    (tmp_path / "docs" / "page.md").write_text(page)
    return tmp_path


def test_a_number_traces_only_to_a_file_its_own_section_names(tmp_path):
    root = _site(tmp_path, """# Page

## Named

MOSAIC is 0.09 behind (`results/run/tests.csv`), and 0.087 at three decimals; 0.088 is not
in the file, nor is 0.9.

```yaml
target: 0.97   # code is not prose
```

<!-- table: results/run/tests.csv -->
| condition | mean_diff |
| mosaic | 1.234 |
<!-- /table -->

## Unnamed

The same 0.09 here names no file.
""")
    found = {(n.section, n.text): n.traced for n in prose_numbers.scan(root)}
    assert found == {("Named", "0.09"): True, ("Named", "0.087"): True,
                     ("Named", "0.088"): False, ("Named", "0.9"): False,
                     ("Unnamed", "0.09"): False}


def test_a_new_untraced_number_or_a_stale_ledger_entry_fails_the_check(tmp_path):
    root = _site(tmp_path, "# Page\n\nA rate of 0.42 from nowhere.\n")
    ledger = tmp_path / "ledger.csv"
    rows = prose_numbers.ledger_rows(prose_numbers.scan(root))
    assert rows == [{"page": "docs/page.md", "section": "Page", "number": "0.42",
                     "count": "1"}]
    ledger.write_text(prose_numbers.ledger_text(rows))
    assert prose_numbers.differences(rows, ledger) == []
    (tmp_path / "docs" / "page.md").write_text("# Page\n\nA rate of 0.42, and 0.43.\n")
    grown = prose_numbers.ledger_rows(prose_numbers.scan(root))
    (new,) = prose_numbers.differences(grown, ledger)
    assert "0.43 is untraced" in new
    (tmp_path / "docs" / "page.md").write_text("# Page\n\nNo rate (`results/run/`).\n")
    (stale,) = prose_numbers.differences(prose_numbers.ledger_rows(
        prose_numbers.scan(root)), ledger)
    assert "0.42 is listed 1 more times" in stale


def test_the_numbers_prose_writes_are_found_and_versions_links_and_code_are_not():
    def found(text: str) -> list[str]:
        return [m.group() for m in prose_numbers.DECIMAL.finditer(prose_numbers.visible(text))]

    assert found("1.10-1.59x faster, 0.81-0.98x slower") == ["1.10", "1.59", "0.81", "0.98"]
    assert found("hit rates .133 and .30, a rate of 1.5e-3, −0.05 behind") == [
        ".133", ".30", "1.5e-3", "−0.05"]
    assert found("torch 2.13.0, v0.5, [a run](results/0.5/x.csv), https://arxiv.org/abs/2106.05"
                 "091 and `0.97` in code") == []
    assert found("the paper's Sec. 2.1, Section 2.5, Secs. 3.3-3.4 and § 4.2 give 0.19") == [
        "0.19"]
    assert found("Python 3.10 or newer, 0.25 s") == ["0.25"]
    assert found("as in Sec. 3 -0.09 lower, Section 2 - 0.3 apart") == ["-0.09", "0.3"]
    assert prose_numbers.traces("0.09", [0.085]) and not prose_numbers.traces("0.09", [0.0849])
    assert prose_numbers.traces("1.5e-3", [0.00152]) and not prose_numbers.traces("1.5e-3",
                                                                                  [0.0016])
    assert prose_numbers.traces("−0.05", [0.05]) and prose_numbers.traces(".30", [0.3])


def test_a_page_names_data_with_a_relative_path(tmp_path):
    root = _site(tmp_path, "# Page\n\n<!-- table: ../docs/results/run/tests.csv -->\n"
                           "<!-- /table -->\n\nMOSAIC is 0.087 behind.\n")
    (number,) = prose_numbers.scan(root)
    assert number.traced
