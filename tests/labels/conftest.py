"""Fixtures of the label tests (the world itself is built in ``flat_world.py``)."""

from __future__ import annotations

import pytest
from flat_world import flat_calibration

from navviz.session import Calibration


@pytest.fixture
def calibration() -> Calibration:
    return flat_calibration()
