"""Small closed-loop settings: a short route with one right turn, a tiny camera and laser."""

from __future__ import annotations

import pytest

from navviz.drive import DriveConfig

# (0,0) north to (0,1), right turn, east towards (1,1): ~120 m from the start used here
SHORT_ROUTE = "0,0;0,1;1,1"


def tiny(**kw) -> DriveConfig:
    base = dict(world_seed=0, route=SHORT_ROUTE, start_m=60.0, image_hw=(48, 96), laser_azimuth_steps=360,
                max_s=40.0, seed=1)
    return DriveConfig(**(base | kw))


@pytest.fixture(scope="session")
def oracle_run(tmp_path_factory):
    from navviz.drive import run_drive

    out = tmp_path_factory.mktemp("drive") / "oracle"
    return run_drive(tiny(model="oracle"), out)
