"""Flat-ground projection, trajectories and the swept footprint against OpenCV and by hand."""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
from flat_world import flat_calibration
from hypothesis import given, settings
from hypothesis import strategies as st

from navviz.geometry import invert_T
from navviz.labels import (
    cut_polyline,
    footprint_mask,
    ground_to_image_homography,
    pixel_ground_xy,
    project_vehicle_points,
    resample_polyline,
)
from navviz.labels.trajectory import future_trajectory_from_poses
from navviz.session import Calibration


def _cv2_project(points_vehicle: np.ndarray, cal: Calibration) -> np.ndarray:
    T = invert_T(cal.T_vehicle_camera)
    rvec, _ = cv2.Rodrigues(T[:3, :3])
    uv, _ = cv2.projectPoints(points_vehicle.astype(np.float64), rvec, T[:3, 3], cal.K, cal.dist)
    return uv.reshape(-1, 2)


def test_homography_and_projection_agree_with_cv2(calibration: Calibration) -> None:
    ground = np.array([[6.0, 0.0, 0.0], [12.0, -3.0, 0.0], [25.0, 4.0, 0.0], [8.0, 1.2, 0.0]])
    want = _cv2_project(ground, calibration)
    H = ground_to_image_homography(calibration)
    q = np.c_[ground[:, :2], np.ones(len(ground))] @ H.T
    np.testing.assert_allclose(q[:, :2] / q[:, 2:], want, atol=1e-6)
    uv, depth, valid = project_vehicle_points(ground, calibration)
    np.testing.assert_allclose(uv, want, atol=1e-3)
    assert valid.all() and (depth > 0).all()


def test_points_behind_camera_are_not_valid(calibration: Calibration) -> None:
    _, _, valid = project_vehicle_points(np.array([[-2.0, 0.0, 0.0], [0.5, 0.0, 1.0]]), calibration)
    assert not valid.any()


@settings(max_examples=20, deadline=None)
@given(k1=st.floats(-0.2, 0.2), k2=st.floats(-0.05, 0.05), u=st.integers(0, 239), v=st.integers(70, 119))
def test_pixel_ground_round_trips_through_cv2_with_distortion(k1: float, k2: float, u: int, v: int) -> None:
    base = flat_calibration()
    cal = Calibration(base.K, np.array([k1, k2, 0.001, -0.001, 0.0]), base.image_hw, base.T_vehicle_camera,
                      base.T_vehicle_laser)
    xy, depth, hit = pixel_ground_xy(cal)
    if not hit[v, u]:
        return
    g = np.array([[xy[v, u, 0], xy[v, u, 1], 0.0]])
    np.testing.assert_allclose(_cv2_project(g, cal)[0], [u + 0.5, v + 0.5], atol=0.05)


def test_cut_and_resample_polyline() -> None:
    xy = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]])
    np.testing.assert_allclose(cut_polyline(xy, 5.0), [[0, 0], [3, 0], [3, 2]])
    r = resample_polyline(np.array([[0.0, 0.0], [0.0, 0.0], [2.0, 0.0]]), 0.5)
    np.testing.assert_allclose(r[:, 0], [0, 0.5, 1.0, 1.5, 2.0])


def test_future_trajectory_is_in_the_vehicle_frame() -> None:
    # drive north (yaw pi/2) from (10, 20): in the vehicle frame that is straight ahead (+x)
    t = np.arange(50) * 0.1
    poses = np.stack([np.full(50, 10.0), 20.0 + 2.0 * t, np.zeros(50), np.full(50, np.pi / 2)], 1)
    xy = future_trajectory_from_poses(t, poses, t0_s=1.05, max_distance_m=4.0, spacing_m=1.0)
    np.testing.assert_allclose(xy, [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0]], atol=1e-9)


def test_footprint_is_the_swept_band(calibration: Calibration) -> None:
    width, max_d = 2.0, 20.0
    centre = np.stack([np.linspace(0, 30, 61), np.zeros(61)], 1)
    mask = footprint_mask(centre, width, calibration, max_d)
    xy, _, hit = pixel_ground_xy(calibration)
    x, y = xy[..., 0], xy[..., 1]
    inside = hit & (np.abs(y) <= width / 2) & (x <= max_d) & (np.hypot(x, y) <= max_d)
    edge = (np.abs(np.abs(y) - width / 2) < 0.05) | (np.abs(np.hypot(x, y) - max_d) < 0.05)
    assert mask.sum() > 500
    assert np.array_equal(mask[~edge], inside[~edge])
    # a ground point on the centre line at 10 m lands on a path pixel, one 1.5 m aside does not
    uv = np.floor(_cv2_project(np.array([[10.0, 0.0, 0.0], [10.0, 1.5, 0.0]]), calibration)).astype(int)
    assert mask[uv[0, 1], uv[0, 0]] and not mask[uv[1, 1], uv[1, 0]]


def test_footprint_follows_a_left_curve(calibration: Calibration) -> None:
    a = np.linspace(0, np.pi / 2, 60)
    r = 12.0
    centre = np.stack([r * np.sin(a), r * (1 - np.cos(a))], 1)  # turns left
    mask = footprint_mask(centre, 1.6, calibration, 30.0)
    xy, _, _ = pixel_ground_xy(calibration)
    d = np.abs(np.hypot(xy[..., 0], xy[..., 1] - r) - r)
    assert mask.any() and (d[mask] <= 0.8 + 0.05).all()
    cols = np.nonzero(mask)[1]
    assert cols.mean() < calibration.image_hw[1] / 2  # the path bends to the left of the image


def test_pixel_ground_is_kept_per_camera_read_only() -> None:
    """``pixel_ground_xy`` is kept per camera (the weak labels ask for it every frame): the
    same arrays as computed afresh, which no caller may change; another camera gets its own."""
    from navviz.labels.projection import _pixel_ground_xy

    cal = flat_calibration()
    got = pixel_ground_xy(cal)
    for a, b in zip(got, _pixel_ground_xy(cal), strict=True):
        np.testing.assert_array_equal(a, b)
        assert not a.flags.writeable
    assert pixel_ground_xy(cal)[0] is got[0]
    other = replace(cal, K=cal.K * np.array([[1.1], [1.1], [1.0]]))
    np.testing.assert_array_equal(pixel_ground_xy(other)[0], _pixel_ground_xy(other)[0])
