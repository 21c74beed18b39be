"""Fixtures of the importer tests: one small simulated drive, made once per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

from navviz.sim.config import SimConfig
from navviz.sim.simulate import simulate

# 40 frames at 96x160 with a 16 x 360 laser: a real simulated drive, small enough to write as bags quickly
SMALL_DRIVE = SimConfig(frames=40, image_hw=(96, 160), laser_azimuth_steps=360, truth_classes=False)


@pytest.fixture(scope="session")
def sim_drive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A simulated session (the original every import is compared with)."""
    return simulate(SMALL_DRIVE, tmp_path_factory.mktemp("sim") / "drive")
