"""Fixtures of every learner test (tests/agents/); folders add their own conftest.py."""

import pytest
import torch


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Small networks on shared CI cores run far faster on one thread."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
