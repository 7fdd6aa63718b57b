"""Fixtures shared by the tests of oracles (``human/conftest.py`` adds the page's server)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from oracles.labels.store import LabelStore


@pytest.fixture
def store(tmp_path) -> Iterator[LabelStore]:
    """An empty label store at ``tmp_path / "labels.sqlite"``, closed after the test.

    A test module that needs it filled overrides it by a fixture of the same name that takes
    this one (``def store(store): ...``).
    """
    with LabelStore(tmp_path / "labels.sqlite") as db:
        yield db
