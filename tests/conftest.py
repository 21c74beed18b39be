"""Fixtures shared by every test folder (the factories live in ``tests/factories.py``)."""

from __future__ import annotations

from pathlib import Path

import pytest
from factories import write_tiny_session


@pytest.fixture
def tiny_session(tmp_path: Path) -> Path:
    """Path of a freshly written 20-frame synthetic session."""
    return write_tiny_session(tmp_path / "tiny")
