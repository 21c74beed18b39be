"""Shared fixtures of the simulator tests: one world (built once) and small sensor models."""

from __future__ import annotations

import numpy as np
import pytest

from navviz.sim.world import World, build_world


@pytest.fixture(scope="session")
def world() -> World:
    """The campus of world seed 0 (about a second to build)."""
    return build_world(0)


@pytest.fixture(scope="session")
def rng() -> np.random.Generator:
    return np.random.default_rng(0)
