"""The reference documentation builds with warnings as errors (as ``make docs`` does), and the
install instructions agree with ``pyproject.toml`` and the ``Makefile``."""

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest
from packaging.specifiers import SpecifierSet

ROOT = Path(__file__).resolve().parents[1]
DOCS_EXTRA = ("sphinx", "furo", "myst_parser", "sphinx_autodoc_typehints",
              "sphinxcontrib.autodoc_pydantic", "sphinxarg")


def test_docs_extra_is_installed():
    missing = [m for m in DOCS_EXTRA if importlib.util.find_spec(m.split(".")[0]) is None
               or importlib.util.find_spec(m) is None]
    assert not missing, (f"the docs extra is not installed (missing {missing}); run "
                         "`pip install -e '.[test,docs]'` (make test does)")


def test_docs_build_without_warnings(tmp_path):
    if importlib.util.find_spec("sphinx") is None:
        pytest.fail("sphinx is missing: pip install -e '.[test,docs]' (make test does)")
    build = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
         "-d", str(tmp_path / "doctrees"), str(ROOT / "docs"), str(tmp_path / "html")],
        capture_output=True, text=True, cwd=ROOT, timeout=600)
    problems = [line for line in build.stderr.splitlines()
                if "WARNING" in line or "ERROR" in line]
    assert build.returncode == 0, "\n".join(problems) or build.stderr[-3000:]
    html = tmp_path / "html"
    pages = {p.relative_to(html).as_posix() for p in html.rglob("*.html")}
    assert {"index.html", "concepts.html", "cli.html", "_generated/configs.html",
            "_generated/envs/prefenvs-SocialNav-v0.html"} <= pages
    cli = (html / "cli.html").read_text()
    assert "--list-metrics" in cli and "labels" in cli  # generated from the parser
    configs = (html / "_generated/configs.html").read_text()
    assert "total_timesteps" in configs and "pebble" in configs  # from the pydantic models
    env = (html / "_generated/envs/prefenvs-SocialNav-v0.html").read_text()
    assert "Observation Space" in env and "Rewards" in env  # from the env docstring


INSTALL_DOCS = ("README.md", "docs/installation.md")
PYTHON_MENTION = re.compile(r"\bPython (3\.\d+)( or newer)?")


def test_the_install_docs_state_the_python_of_pyproject():
    # a regex, not tomllib: this check must run on every Python that requires-python admits
    (spec,) = re.findall(r'^requires-python\s*=\s*"([^"]+)"',
                         (ROOT / "pyproject.toml").read_text(), re.M)
    spec = SpecifierSet(spec)
    (lowest,) = [s.version for s in spec if s.operator == ">="]
    assert all(s.operator in (">=", "!=") for s in spec), f"{spec}: say more than 'or newer'"
    for doc in INSTALL_DOCS:
        found = PYTHON_MENTION.findall((ROOT / doc).read_text())
        assert found, f"{doc} does not say which Python it needs"
        assert set(found) == {(lowest, " or newer")}, (
            f"{doc} says {['Python ' + v + o for v, o in found]}; pyproject.toml requires {spec}")


def test_the_install_docs_give_the_cpu_torch_index_that_make_reads():
    makefile = (ROOT / "Makefile").read_text()
    assert re.search(r"^TORCH_INDEX_URL \?=$", makefile, re.M), "empty default: pip's own index"
    for doc in INSTALL_DOCS:
        text = (ROOT / doc).read_text()
        assert "TORCH_INDEX_URL=https://download.pytorch.org/whl/cpu" in text, doc
        assert "the CPU wheel on Linux" not in text, doc  # PyPI's Linux torch is the CUDA build


MYST_ROLE = re.compile(r"\{(?:py:)?[a-z]+\}`[^`]*`")
EVAL_RST = re.compile(r"^```\{eval-rst\}", re.M)
REFERENCE_PAGES = {"api.md": "the autodoc directives of the Python API page",
                   "cli.md": "the argparse directive that generates the command reference"}
"""The pages whose ``eval-rst`` blocks stay (GitHub shows them as text; Sphinx needs them)."""


def _written_pages() -> list[Path]:
    skip = {"_build", "_generated"}
    return [ROOT / "README.md", ROOT / "CONTRIBUTING.md",
            *(p for p in sorted((ROOT / "docs").rglob("*.md"))
              if not skip & set(p.relative_to(ROOT / "docs").parts))]


def test_the_docs_read_on_github_without_myst_roles():
    """Links are Markdown links and names code spans, so GitHub shows them as Sphinx does.

    A ``{doc}`page``` role or a ``{py:class}`X``` role shows on GitHub as raw text; only the
    API page may use them.
    """
    roles = {p.relative_to(ROOT).as_posix(): MYST_ROLE.findall(p.read_text())
             for p in _written_pages() if p.name != "api.md"}
    roles = {page: found for page, found in roles.items() if found}
    assert not roles, ("MyST roles show as raw text on GitHub; write [text](page.md) for "
                       f"{{doc}} and a `code span` for {{py:...}}: {roles}")
    blocks = {p.relative_to(ROOT).as_posix(): len(EVAL_RST.findall(p.read_text()))
              for p in _written_pages() if p.name not in REFERENCE_PAGES}
    blocks = {page: n for page, n in blocks.items() if n}
    assert not blocks, ("eval-rst blocks show as raw text on GitHub; move autodoc directives "
                        f"to docs/api.md and link there: {blocks}")


def test_the_role_check_finds_a_planted_role():
    assert MYST_ROLE.findall("see {doc}`teachers` and {py:class}`~oracles.Choice`.") == [
        "{doc}`teachers`", "{py:class}`~oracles.Choice`"]
    assert not MYST_ROLE.findall("see [Teachers](teachers.md) and `Choice`; ```{eval-rst}")


def test_the_time_claims_say_what_was_measured():
    """"In seconds" and "half a minute" come with the measured time and the machine."""
    readme = " ".join((ROOT / "README.md").read_text().split())
    examples = " ".join((ROOT / "docs/examples.md").read_text().split())
    measured = re.compile(r"\d+ s on a \d+-core machine")
    demo = readme[readme.index("`make demo` runs the main job"):][:200]
    assert measured.search(demo), demo
    assert "--smoke` runs each in seconds)" not in readme  # label_in_browser takes ~30 s
    for text in (readme, examples):
        at = text.index("label_in_browser.py --smoke")
        assert measured.search(text[at:at + 120]), text[at:at + 120]
