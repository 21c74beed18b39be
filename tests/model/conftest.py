"""Fixtures of the model tests: synthetic samples, one torch thread."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import torch

sys.path.insert(0, str(Path(__file__).parent))
from synthetic import synthetic_samples  # noqa: E402

from navviz.model import SampleArrays  # noqa: E402


@pytest.fixture
def samples() -> SampleArrays:
    return synthetic_samples()


@pytest.fixture(autouse=True)
def _one_thread():
    """Keep the 2-core machine usable for others while the model tests run."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
