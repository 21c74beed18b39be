"""Pure drawing of the page: camera overlays, map views, the ground texture."""

from __future__ import annotations

import numpy as np
from factories import tiny_calibration

from navviz.session import LaserScan
from navviz.ui import render
from navviz.ui.mapview import MapCanvas


def test_camera_overlay_tints_the_path_and_draws_toggles() -> None:
    calib = tiny_calibration(64, 96)
    img = np.full((64, 96, 3), 100, np.uint8)
    prob = np.zeros((64, 96), np.float32)
    prob[40:, 30:60] = 1.0
    off = render.Toggles(real_mask=False, laser=False, centre_line=False)
    out = render.camera_overlay(img, prob, calib, off)
    assert out[50, 45, 1] > out[50, 45, 0] + 30 and np.array_equal(out[10, 10], img[10, 10])
    real = np.zeros((64, 96), bool)
    real[30:50, 10:20] = True
    with_real = render.camera_overlay(img, prob, calib, render.Toggles(True, False, False), real_mask=real)
    assert (with_real != out).any(axis=2)[30:50, 10:20].any()
    ahead = np.array([[10.0, 0.0, 0.5], [15.0, 1.0, 0.5]], np.float32)
    scan = LaserScan(ahead, np.zeros(2, np.uint8), np.zeros(2, np.uint8))
    with_laser = render.camera_overlay(img, np.zeros_like(prob), calib, render.Toggles(False, True, False), scan=scan)
    assert 1 <= int((with_laser != img).any(axis=2).sum()) <= 2  # one pixel per point in view



def test_map_view_centres_the_current_pose_and_ground_texture_faces_forward() -> None:
    from navviz.session import Georef

    georef = Georef(np.array([[0.5, 0, -50.0], [0, -0.5, 50.0]]), (30.0, 120.0))  # 0.5 m/px, 200x200 px map
    map_rgb = np.full((200, 200, 3), 230, np.uint8)
    map_rgb[:, 150:] = (0, 0, 255)  # east of x = 25 m is blue
    traj = np.stack([np.linspace(-20, 20, 50), np.zeros(50)], 1)
    canvas = MapCanvas(map_rgb, georef, traj, traj, traj)
    view = canvas.view(np.array([0.0, 0.0]), 40.0, 80, [], [], (np.array([0.0, 0.0]), 0.0), traj[25], traj[25])
    assert view.shape == (80, 80, 3)
    assert view[40, 40].tolist() != [230, 230, 230]  # the current-pose marker sits in the middle
    # vehicle at x = 10 m heading east: the blue block (x > 25 m) is 15+ m ahead = right side of the texture
    tex = canvas.ground_texture(np.array([10.0, 0.0, 0.0]), 40.0, 80)
    assert tex[40, 75, 2] == 255 and tex[40, 75, 0] == 0 and tex[40, 5, 2] != 255
    # heading north: "ahead" is north, the blue block is now to the right (-y in the vehicle
    # frame): the upper rows, as viser lays rows down along +y (the browser test checks the page)
    tex_n = canvas.ground_texture(np.array([24.0, 0.0, np.pi / 2]), 40.0, 80)
    assert tex_n[5, 40, 2] == 255 and tex_n[75, 40, 2] != 255


def test_laser_thinning_keeps_one_return_per_voxel_and_all_sparse_ones() -> None:
    from navviz.ui.panels.scene import thin_laser

    rng = np.random.default_rng(0)
    dense = rng.uniform(0.0, 0.1, (500, 3)).astype(np.float32) + np.float32(2.0)  # one 15 cm cube near the car
    sparse = np.stack([np.linspace(-40, 40, 50), np.full(50, -3.0), np.full(50, 1.0)], 1).astype(np.float32)
    pts = np.concatenate([dense, sparse])
    keep = thin_laser(pts)
    assert np.all(np.diff(keep) > 0)  # ascending: the scan order stays
    assert len(keep) <= 1 + 8 + 50 and set(range(500, 550)) <= set(keep.tolist())  # every sparse return kept
    assert len(thin_laser(np.zeros((0, 3), np.float32))) == 0


def test_centre_line_follows_the_vehicle_region_not_an_island() -> None:
    calib = tiny_calibration(64, 96)
    img = np.full((64, 96, 3), 100, np.uint8)
    prob = np.zeros((64, 96), np.float32)
    prob[30:, 40:50] = 0.9  # the path from the bottom edge up
    prob[2:8, 85:95] = 0.9  # an island at the top-right corner
    line_only = render.Toggles(real_mask=False, laser=False, centre_line=True)
    no_line = render.Toggles(real_mask=False, laser=False, centre_line=False)
    drawn = (render.camera_overlay(img, prob, calib, line_only) != render.camera_overlay(img, prob, calib, no_line)).any(axis=2)
    rows = np.nonzero(drawn.any(axis=1))[0]
    assert rows.min() >= 28 and drawn[45, 43:47].any()  # the stroke stays on the path (2 px wide)


def test_laser_overlay_keeps_returns_that_round_off_the_image() -> None:
    """Issue 21, High 1: a return at u = 647.6 of a 648-wide image rounded to column 648
    and raised IndexError in the redraw (the tab froze)."""
    from factories import tiny_calibration

    from navviz.session import LaserScan
    from navviz.ui.render import Toggles, camera_overlay

    cal = tiny_calibration(314, 648)
    z = 10.0
    pts_cam = np.array([[(647.6 - cal.K[0, 2]) * z / cal.K[0, 0], (313.7 - cal.K[1, 2]) * z / cal.K[1, 1], z, 1.0],
                        [(-0.6 - cal.K[0, 2]) * z / cal.K[0, 0], 0.0, z, 1.0],
                        [0.0, 0.0, z, 1.0]])
    pts = (cal.T_vehicle_camera @ pts_cam.T).T[:, :3].astype(np.float32)
    scan = LaserScan(pts, np.zeros(3, np.uint8), np.zeros(3, np.uint8))
    img = np.zeros((314, 648, 3), np.uint8)
    out = camera_overlay(img, np.zeros((314, 648), np.float32), cal, Toggles(laser=True, centre_line=False),
                         scan=scan)
    assert out[157, 324].any(), "the return in the middle is drawn"
    assert not out[313, 647].any() and not out[157, 0].any(), "the ones rounding off the image are not"


def test_scale_bar_is_its_length_on_the_ground_and_the_north_arrow_points_north() -> None:
    """Issue 21 (what a researcher misses): the instruction's scale bar and north arrow."""
    grey = np.full((192, 192, 3), 128, np.uint8)
    mpp = 22.0 / 192  # the instruction's 22 m crop, upscaled to 192 px
    for north in (0.0, np.pi / 2, np.pi, -np.pi / 4):
        out = render.scale_and_north(grey, mpp, north)
        black = np.all(out < 40, axis=-1)
        # the bar: its two end ticks (the rows just below the bar, where only they are black) lie 5 m apart
        spans = []
        for y in range(144, 192):
            cols = np.flatnonzero(black[y, : 192 // 2])
            groups = np.split(cols, np.flatnonzero(np.diff(cols) > 1) + 1) if len(cols) else []
            if len(groups) == 2:
                spans.append(float(groups[1].mean() - groups[0].mean()))
        assert spans and all(abs(d - 5.0 / mpp) <= 1.0 for d in spans), (spans, 5.0 / mpp)
        # the arrow: its black pixels in the top-right disc lie on the side north points to
        ys, xs = np.nonzero(black[:96, 96:])
        centre = np.array([192 - 96 - max(6, 192 // 40) - max(10, 192 // 14), max(6, 192 // 40) + max(10, 192 // 14)])
        d = np.array([-np.sin(north), -np.cos(north)])  # picture x right, y down
        offset = np.array([xs.mean(), ys.mean()]) - centre
        assert offset @ d > 1.0, (north, offset)
