"""Every Python and shell block of the README and the docs runs as printed.

A fenced block tagged ``python``, ``bash``, ``sh`` or ``shell`` is run in a fresh process in an
empty folder that holds the project's ``configs/`` and ``examples/`` (as a user who cloned the
repository would have them), with the project's venv first on PATH. Command synopses and paper-scale
commands that take hours are ``text`` blocks: documented, not run. A runnable block that
cannot run here (it waits for a person, or is CI itself) says so in a comment right above it,
``<!-- not run by tests/test_readme.py: REASON -->``; there may be only a few, each with a
reason. The blocks of a docs page run in order in one folder, so a block may use what an
earlier one wrote. The README's blocks are the front page's examples, which a reader copies one
at a time: each runs alone, in a folder of its own (and each is its own test, so they spread
over the xdist workers).
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
RUNNABLE = {"python": "python", "bash": "bash", "sh": "bash", "shell": "bash"}
FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.S | re.M)
NOT_RUN = re.compile(r"<!-- not run by tests/test_readme\.py: (.+?) -->\s*$")
MAX_NOT_RUN = 4


def blocks(path: Path) -> list[tuple[int, str, str, str | None]]:
    """(line, language, code, reason not run or None) of every runnable block of a file."""
    text = path.read_text()
    out = []
    for m in FENCE.finditer(text):
        lang = RUNNABLE.get(m.group(1).lower())
        if lang:
            before = text[:m.start()].rstrip("\n").rsplit("\n", 1)[-1]
            marker = NOT_RUN.search(before)
            out.append((text.count("\n", 0, m.start()) + 1, lang, m.group(2),
                        marker.group(1) if marker else None))
    return out


README = REPO / "README.md"
FILES = [README, *sorted((REPO / "docs").rglob("*.md"))]


def test_the_readme_has_runnable_blocks_and_few_exceptions():
    found = [b for path in FILES for b in blocks(path)]
    assert len([b for b in found if b[3] is None]) >= 10
    assert len([b for b in found if b[3] is not None]) <= MAX_NOT_RUN


def _run_blocks(found, folder: Path) -> None:
    for shipped in ("configs", "examples"):  # what a user who cloned the repository has
        (folder / shipped).symlink_to(REPO / shipped)
    env = dict(os.environ, PATH=os.pathsep.join([str(Path(sys.executable).parent),
                                                   os.environ.get("PATH", "")]),
               MPLBACKEND="Agg", MUJOCO_GL="egl", PYOPENGL_PLATFORM="egl")
    for name, line, lang, code in found:
        cmd = [sys.executable, "-c", code] if lang == "python" else ["bash", "-euo", "pipefail",
                                                                      "-c", code]
        res = subprocess.run(cmd, cwd=folder, env=env, capture_output=True, text=True,
                             timeout=600)
        assert res.returncode == 0, (
            f"{name}:{line} ({lang} block) failed with exit code {res.returncode}\n"
            f"--- code ---\n{code}\n--- output (tail) ---\n{(res.stdout + res.stderr)[-3000:]}"
        )


README_BLOCKS = [(README.name, line, lang, code)
                 for line, lang, code, reason in blocks(README) if reason is None]


@pytest.mark.parametrize("block", README_BLOCKS, ids=lambda b: f"README.md:{b[1]}")
def test_each_readme_block_runs_alone(block, tmp_path):
    _run_blocks([block], tmp_path)


@pytest.mark.parametrize("doc", FILES[1:], ids=lambda p: str(p.relative_to(REPO)))
def test_every_block_runs_as_printed(doc, tmp_path):
    found = [(doc.name, line, lang, code) for line, lang, code, reason in blocks(doc)
             if reason is None]
    if not found:
        pytest.skip(f"{doc.name} has no runnable block")
    _run_blocks(found, tmp_path)
