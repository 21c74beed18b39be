"""Camera and laser see the same geometry; renders are deterministic and look like a road."""

from __future__ import annotations

import numpy as np
import pytest

from navviz.geometry import T_world_vehicle, invert_T, project_points, transform_points
from navviz.session import classes as C
from navviz.sim import SimConfig, drive
from navviz.sim.appearance import make_appearance
from navviz.sim.boxes import Boxes
from navviz.sim.render import cast_laser, render_camera
from navviz.sim.sensors import make_camera, make_laser


@pytest.fixture(scope="module")
def scene(world):
    d = drive(world, SimConfig(route="demo", drive_seed=2, frames=260, cars=12, pedestrians=30))
    camera = make_camera((314, 648), 330.0, 1.2, 1.45, np.radians(5.0))
    laser = make_laser(16, 900, 0.3, 1.9, 100.0, 0.02)
    return d, camera, laser, make_appearance(world, 2)


def test_laser_points_on_objects_project_onto_the_same_objects(world, scene):
    d, camera, laser, look = scene
    hits = total = 0
    for i in (20, 120, 250):
        T = T_world_vehicle(*d.poses_xyz_yaw[i])
        boxes = Boxes.concat([world.static, d.moving[i]])
        cam = render_camera(world, look, boxes, camera, T)
        scan = cast_laser(world, boxes, laser, T, np.random.default_rng(i))
        pc = transform_points(invert_T(camera.T_vehicle_camera), scan.points_vehicle_m.astype(np.float64))
        uv, front = project_points(camera.K, pc)
        h, w = camera.image_hw
        ok = front & (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h) & (scan.instance > 0)
        u, v = uv[ok, 0].astype(int), uv[ok, 1].astype(int)
        hits += int(np.sum(cam.instance[v, u] == scan.instance[ok]))
        total += int(ok.sum())
    assert total > 500
    assert hits / total >= 0.95, f"only {hits}/{total} object points land on their object"


def test_ground_points_lie_on_the_ground_and_scan_size(world, scene):
    d, camera, laser, look = scene
    T = T_world_vehicle(*d.poses_xyz_yaw[50])
    scan = cast_laser(world, Boxes.concat([world.static, d.moving[50]]), laser, T, np.random.default_rng(0))
    ground = scan.instance == 0
    assert np.abs(scan.points_vehicle_m[ground, 2]).max() < 0.15  # range noise only
    assert set(np.unique(scan.ring)) <= set(range(16))
    assert np.linalg.norm(scan.points_vehicle_m - laser.T_vehicle_laser[:3, 3], axis=1).max() <= 100.2
    assert len(scan.points_vehicle_m) > 0.4 * 16 * 900


def test_camera_sees_road_below_and_sky_above(world, scene):
    d, camera, laser, look = scene
    T = T_world_vehicle(*d.poses_xyz_yaw[5])
    cam = render_camera(world, look, Boxes.concat([world.static, d.moving[5]]), camera, T)
    h, w = camera.image_hw
    bottom = cam.classes[int(0.85 * h):, int(0.4 * w): int(0.6 * w)]
    assert np.isin(bottom, C.DRIVABLE).mean() > 0.95
    assert (cam.classes[:10] == C.SKY).mean() > 0.3
    assert cam.rgb.std() > 20  # not a flat colour
    again = render_camera(world, look, Boxes.concat([world.static, d.moving[5]]), camera, T)
    assert np.array_equal(again.rgb, cam.rgb) and np.array_equal(again.instance, cam.instance)


def test_appearance_differs_between_drives(world, scene):
    d, camera, laser, _ = scene
    T = T_world_vehicle(*d.poses_xyz_yaw[5])
    boxes = Boxes.concat([world.static, d.moving[5]])
    a = render_camera(world, make_appearance(world, 1), boxes, camera, T)
    b = render_camera(world, make_appearance(world, 2), boxes, camera, T)
    road = np.isin(a.classes, [C.ROAD])
    assert np.array_equal(a.classes, b.classes)
    assert np.abs(a.rgb[road].astype(float).mean(0) - b.rgb[road].astype(float).mean(0)).max() > 2.0
