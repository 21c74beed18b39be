"""Metric functions against hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest

from navviz.evaluate.metrics import (
    centre_line,
    cover_misses,
    cover_rate,
    dyaw,
    iou,
    label_ceiling,
    path_mask,
    path_yaw,
    turn_direction,
    wilson_interval,
)
from navviz.geometry import R_VEHICLE_CAMERA_NOMINAL, invert_T, make_T, project_points, transform_points
from navviz.session import Calibration


def _calib() -> Calibration:
    K = np.array([[200.0, 0, 160], [0, 200.0, 80], [0, 0, 1]])
    return Calibration(K, np.zeros(5), (160, 320), make_T(R_VEHICLE_CAMERA_NOMINAL, np.array([0, 0, 1.5])), np.eye(4))


def _band(calib: Calibration, heading_rad: float, width: float = 2.0) -> np.ndarray:
    """Mask of a straight ground band from 3 m to 20 m along ``heading_rad``, drawn pixel-exactly."""
    h, w = calib.image_hw
    vs, us = np.mgrid[0:h, 0:w]
    from navviz.geometry import pixels_to_ground

    xy, hit = pixels_to_ground(np.stack([us.ravel() + 0.5, vs.ravel() + 0.5], 1), calib.K, calib.T_vehicle_camera)
    c, s = np.cos(heading_rad), np.sin(heading_rad)
    along = xy[:, 0] * c + xy[:, 1] * s
    across = -xy[:, 0] * s + xy[:, 1] * c
    m = hit & (along > 3) & (along < 20) & (np.abs(across) < width / 2)
    return m.reshape(h, w)


def test_iou_hand_case() -> None:
    a = np.zeros((4, 4), bool)
    b = np.zeros((4, 4), bool)
    a[0, :2] = True  # 2 px
    b[0, 1:4] = True  # 3 px, overlap 1
    assert iou(a, b) == pytest.approx(1 / 4)
    assert iou(a, a) == 1.0
    assert iou(np.zeros((2, 2), bool), np.zeros((2, 2), bool)) == 1.0


def test_centre_line_and_cover_rate() -> None:
    pred = np.zeros((4, 6), bool)
    pred[1, 0:4] = True  # centre 1.5
    pred[3, 2:5] = True  # centre 3
    line = centre_line(pred)
    assert line.tolist() == [[3.0, 3.0], [1.5, 1.0]]
    real = np.zeros((4, 6), bool)
    real[3, 3] = True  # covers the row-3 centre (u=3) only
    assert cover_rate(pred, real) == pytest.approx(0.5)
    assert np.isnan(cover_rate(np.zeros((4, 6), bool), real))


def test_cover_misses_split_beyond_and_beside_the_real_mask() -> None:
    real = np.zeros((10, 8), bool)
    real[4:, 2:5] = True  # the weak label spans rows 4-9, columns 2-4
    pred = np.zeros((10, 8), bool)
    pred[0:4, 3] = True  # 4 rows above the label's far end: beyond
    pred[4:6, 6] = True  # 2 rows beside the real path: within
    pred[6:, 3] = True  # 4 rows on it: covered
    beyond, within = cover_misses(pred, real)
    assert (beyond, within) == (pytest.approx(0.4), pytest.approx(0.2))
    assert cover_rate(pred, real) + beyond + within == pytest.approx(1.0)
    assert cover_misses(pred, np.zeros_like(real)) == (1.0, 0.0)  # no label: everything is beyond it
    assert all(np.isnan(cover_misses(np.zeros_like(pred), real)))


def test_beyond_the_label_is_split_by_where_the_label_ends() -> None:
    from navviz.frame import frame_metrics
    from navviz.labels import PathLabel

    def label(mask: np.ndarray, blocked: bool) -> PathLabel:
        return PathLabel(mask, np.zeros_like(mask), np.zeros_like(mask), blocked=blocked)

    calib = _calib()
    real = _band(calib, 0.0)
    rows = np.nonzero(real.any(axis=1))[0]
    pred = real.copy()
    pred[rows.min() - 5: rows.min()] = real[rows.min()]  # painted 5 rows on past the label's end
    blocked = frame_metrics(pred, label(real, True), None, {}, calib)  # the label ends at an obstacle
    assert blocked["miss_beyond"] == pytest.approx(5 / (len(rows) + 5))
    assert (blocked["miss_beyond_obstacle"], blocked["miss_beyond_limit"]) == (blocked["miss_beyond"], 0.0)
    free = frame_metrics(pred, label(real, False), None, {}, calib)  # it ends at its length limit
    assert (free["miss_beyond_obstacle"], free["miss_beyond_limit"]) == (0.0, blocked["miss_beyond"])
    nothing = frame_metrics(np.zeros_like(real), label(real, True), None, {}, calib)
    assert np.isnan(nothing["miss_beyond_obstacle"]) and np.isnan(nothing["miss_beyond_limit"])


def test_ground_centre_line_matches_projection() -> None:
    calib = _calib()
    # a ground point 10 m ahead, 0 m lateral must be on the image's centre column
    p_cam = transform_points(invert_T(calib.T_vehicle_camera), np.array([[10.0, 0.0, 0.0]]))
    uv, front = project_points(calib.K, p_cam)
    assert front[0] and uv[0, 0] == pytest.approx(160.0)


@pytest.mark.parametrize("heading_deg", [0.0, 15.0, -25.0])
def test_path_yaw_recovers_band_heading(heading_deg: float) -> None:
    calib = _calib()
    yaw = np.degrees(path_yaw(_band(calib, np.radians(heading_deg)), calib))
    # the per-row mean of a slanted band is biased near the image border; a few degrees is honest
    assert yaw == pytest.approx(heading_deg, abs=4.0)


def test_dyaw_and_turn_direction() -> None:
    calib = _calib()
    straight, left, right = (_band(calib, np.radians(a)) for a in (0.0, 35.0, -35.0))
    assert dyaw(straight, straight, calib) == pytest.approx(0.0, abs=1e-6)
    assert dyaw(left, straight, calib) == pytest.approx(35.0, abs=5.0)
    assert turn_direction(straight, calib) == "straight"
    assert turn_direction(left, calib) == "left"
    assert turn_direction(right, calib) == "right"
    assert turn_direction(np.zeros(calib.image_hw, bool), calib) is None


def test_label_ceiling_is_the_label_at_image_size_and_blurs_it_at_a_coarse_one() -> None:
    calib = _calib()
    band = _band(calib, np.radians(15.0))
    same = path_mask(label_ceiling(band, calib.image_hw))
    assert np.array_equal(same, band)  # a network as fine as the image loses nothing
    coarse = label_ceiling(band, (32, 64))
    assert coarse.shape == band.shape and coarse.dtype == np.float32 and 0.0 <= coarse.min() <= coarse.max() <= 1.0
    c = iou(path_mask(coarse), band)
    assert 0.7 < c < 1.0  # the band's far, thin end is a pixel or two of a 32-row image
    assert iou(path_mask(label_ceiling(band, (80, 160))), band) > c  # finer is closer


def test_wilson_interval_against_hand_computed_cases() -> None:
    # 18 of 21: p 0.857, z^2/n 0.18293; centre (p + z^2/2n) / (1 + z^2/n) = 0.80193,
    # half-width z sqrt(p(1-p)/n + z^2/4n^2) / (1 + z^2/n) = 0.14827
    lo, hi = wilson_interval(18, 21)
    assert lo == pytest.approx(0.65366, abs=1e-4) and hi == pytest.approx(0.95020, abs=1e-4)
    # none and all: one end at the bound, the other at (z^2/n) / (1 + z^2/n) = 0.15464 from it
    assert wilson_interval(0, 21) == pytest.approx((0.0, 0.15464), abs=1e-4)
    assert wilson_interval(21, 21) == pytest.approx((0.84536, 1.0), abs=1e-4)
    assert wilson_interval(50, 100)[1] - wilson_interval(50, 100)[0] < wilson_interval(5, 10)[1] - wilson_interval(5, 10)[0]
    with pytest.raises(ValueError, match="hits <= n"):
        wilson_interval(3, 2)
