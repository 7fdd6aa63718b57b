"""Fixtures shared by the whole suite (folders add their own conftest.py)."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
"""The project root (configs/, README.md)."""

_OWN_BASETEMP = "_prefenvs_own_basetemp"


def pytest_configure(config: pytest.Config) -> None:
    """Give the run one fresh tmp root of its own (unless ``--basetemp`` names one).

    Pytest's default root (``pytest-of-<user>/pytest-<n>``) stays in the system's temporary
    folder after every run; this one is removed when the run passes (kept, and named, when
    it fails). xdist's workers get sub-folders of it from the controller.
    """
    if hasattr(config, "workerinput"):  # an xdist worker: the cores are shared out already
        for threads in ("OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ.setdefault(threads, "1")
    if config.option.basetemp is None and not hasattr(config, "workerinput"):
        config.option.basetemp = tempfile.mkdtemp(prefix="prefenvs-pytest-")
        setattr(config, _OWN_BASETEMP, config.option.basetemp)


SHARED_MODULE_FIXTURES = (
    "agents/mosaic/test_agent.py", "agents/text/test_parser.py", "elmap/test_front.py",
    "experiments/test_resume.py", "oracles/human/test_browser.py", "test_packaging.py",
)
"""Test files whose module-scoped fixture is expensive (a trained model, a browser, a wheel, an
uninterrupted run): under ``make test`` (``--dist loadgroup``) each file runs on one xdist
worker, so the fixture is made once, not once per worker."""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    tests = Path(__file__).resolve().parent
    for item in items:
        path = item.path.resolve()
        if tests not in path.parents:
            continue
        relative = path.relative_to(tests).as_posix()
        if relative in SHARED_MODULE_FIXTURES:
            item.add_marker(pytest.mark.xdist_group(relative))


def pytest_unconfigure(config: pytest.Config) -> None:
    own = getattr(config, _OWN_BASETEMP, None)
    if own is None:
        return
    if getattr(config, "_prefenvs_failed", False):
        print(f"\ntemporary files of this run are kept in {own}")
    else:
        shutil.rmtree(own, ignore_errors=True)


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    session.config._prefenvs_failed = exitstatus not in (0, 5)  # type: ignore[attr-defined]


@pytest.fixture(scope="session", autouse=True)
def _temporary_files_inside_pytest_tmp(tmp_path_factory: pytest.TempPathFactory):
    """Everything the suite writes to a temporary folder goes under pytest's own tmp path.

    SB3 makes a ``SB3-<date>`` log folder for every model that learns without a logger of its
    own (``SB3_LOGDIR`` names one folder instead); ``TMPDIR`` (and :mod:`tempfile`'s cached
    choice) catch the rest, in this process and in the subprocesses the tests start. Pytest
    removes its tmp paths of passing tests (``tmp_path_retention_policy``), so a run leaves
    nothing in the system's temporary folder.
    """
    tmp = tmp_path_factory.mktemp("tmp")
    sb3 = tmp_path_factory.mktemp("sb3-logs")
    # Ray's session folder holds AF_UNIX sockets, whose paths may not exceed 107 bytes: a short
    # folder of its own in the system's temporary folder, removed at the end
    ray = tempfile.mkdtemp(prefix="ray-")
    saved = {key: os.environ.get(key) for key in ("TMPDIR", "SB3_LOGDIR", "RAY_TMPDIR")}
    saved_tempdir = tempfile.tempdir
    os.environ["TMPDIR"], os.environ["SB3_LOGDIR"] = str(tmp), str(sb3)
    os.environ["RAY_TMPDIR"] = ray
    tempfile.tempdir = str(tmp)
    yield
    shutil.rmtree(ray, ignore_errors=True)
    tempfile.tempdir = saved_tempdir
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(0)


@pytest.fixture(scope="session")
def repo() -> Path:
    """The project root."""
    return REPO


@pytest.fixture(scope="session")
def load_script():
    """``load_script("bench/x.py")``: a script of the repository (bench/, tools/) as a module."""
    import importlib.util

    def load(relative: str):
        path = REPO / relative
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    return load


@pytest.fixture(scope="session")
def small_demo() -> np.ndarray:
    """A generated 60-sample reaching demonstration, (60, 3)."""
    from prefenvs.elmap.synthetic import synthetic_demo

    return synthetic_demo("reach", n=60, noise=0.002, seed=0)


@pytest.fixture(scope="session")
def small_front() -> dict:
    """``front_kwargs`` of a front small enough for a unit test."""
    return {"n_evals": 200, "pop_size": 50, "seed": 0}
