"""Small closed-loop settings: a short route with one right turn, a tiny camera and laser."""

from __future__ import annotations

from navviz.drive import DriveConfig

# (0,0) north to (0,1), right turn, east towards (1,1): ~120 m from the start used here
SHORT_ROUTE = "0,0;0,1;1,1"


def tiny(**kw) -> DriveConfig:
    base = dict(world_seed=0, route=SHORT_ROUTE, start_m=60.0, image_hw=(48, 96), laser_azimuth_steps=360,
                max_s=30.0, seed=1, rate_hz=5.0, cars=4, cyclists=1, pedestrians=8, crossers=2)
    return DriveConfig(**(base | kw))
