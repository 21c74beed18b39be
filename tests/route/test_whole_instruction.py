"""The whole-route instruction style and the GPS-only source: under an offset the route's start
stays where it is on the map, and nothing from the precise pose or the alignment enters."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from test_instruction import GEOREF, crossroad_map, red_mask

from navviz.errors import NavvizError
from navviz.route import InstructionConfig, InstructionRenderer, Offset, align_session, frame_instruction, route_points
from navviz.route.localize import gps_only_pose
from navviz.session import DrawnRoute, HeadingLabel, Session

WHOLE = InstructionConfig(style="whole", vehicle_radius_px=0)
AHEAD = InstructionConfig(style="ahead", vehicle_radius_px=0)


def short_route():
    """A drawn route north along x = 0 from y = -10 m to y = 40 m."""
    px = GEOREF.world_to_px(np.array([[0.0, -10.0], [0.0, 40.0]]))
    return route_points(DrawnRoute(px, (HeadingLabel(0, 1, np.pi / 2),)), GEOREF, 2.0)


def green_centroid(img: np.ndarray) -> np.ndarray:
    g = (img[:, :, 1] > 130) & (img[:, :, 0] < 80) & (img[:, :, 2] < 110)
    rows, cols = np.nonzero(g)
    return np.array([cols.mean(), rows.mean()])


@pytest.mark.parametrize("ahead_m", [-1.5, 0.0, 1.5])
def test_the_route_start_stays_on_the_map_under_an_offset(ahead_m: float) -> None:
    route = short_route()
    r = InstructionRenderer(crossroad_map(), GEOREF, route, WHOLE)
    centre = np.array([0.0, -7.5 + ahead_m])  # the vehicle 2.5 m past the start, plus the offset
    inst = r.render(centre, np.pi / 2, float("nan"))
    expected = inst.out_from_world @ np.array([0.0, -10.0, 1.0])  # where the start lies in this crop
    np.testing.assert_allclose(green_centroid(inst.image), expected, atol=1.0)
    cy = WHOLE.vehicle_row_frac * (WHOLE.size_px - 1)
    np.testing.assert_allclose(expected[1] - cy, (2.5 + ahead_m) * WHOLE.px_per_m, atol=1e-6)  # it moves with the crop
    if ahead_m > 0:  # the route is drawn behind the vehicle too, down to the start mark
        assert red_mask(inst.image)[int(cy) + 3: int(expected[1]) - 15].any()


def test_the_legacy_style_starts_the_line_at_the_vehicle_whatever_the_offset() -> None:
    """What issue 18 calls the leak, kept as the style the shipped weights know: the line starts
    at the aligned point, i.e. at the vehicle's true position, however far the offset moved the crop."""
    route = short_route()
    r = InstructionRenderer(crossroad_map(), GEOREF, route, AHEAD)
    cy = AHEAD.vehicle_row_frac * (AHEAD.size_px - 1)
    for ahead_m in (-3.0, 3.0):  # true position y = -6 m (s = 4 m), crop moved ahead_m along the road
        img = r.render(np.array([0.0, -6.0 + ahead_m]), np.pi / 2, 4.0).image
        rows = np.nonzero(red_mask(img).any(axis=1))[0]
        assert abs(rows.max() - (cy + ahead_m * AHEAD.px_per_m)) < 4


def _retimed_copy(src: Path, dst: Path, shift_m: float) -> Path:
    """A copy of a session whose precise poses are moved ``shift_m`` sideways (GPS untouched)."""
    shutil.copytree(src, dst)
    p = np.load(dst / "poses" / "xyz_yaw.npy")
    p[:, 1] += shift_m
    p[:, 3] += 0.2
    np.save(dst / "poses" / "xyz_yaw.npy", p)
    return dst


def test_gps_only_uses_neither_the_precise_pose_nor_the_alignment(tiny_session: Path, tmp_path: Path) -> None:
    other = _retimed_copy(tiny_session, tmp_path / "moved", 2.5)
    a, b = Session.open(tiny_session), Session.open(other)
    al_a, al_b = align_session(a), align_session(b)
    for style in ("ahead", "whole"):
        cfg = InstructionConfig(style=style)
        for f in (3, 12, 19):
            ia = frame_instruction(a, al_a, f, cfg, source="gps_only")
            ib = frame_instruction(b, al_b, f, cfg, source="gps_only")
            assert np.array_equal(ia.image, ib.image)
            pa = frame_instruction(a, al_a, f, cfg, source="pose")
            pb = frame_instruction(b, al_b, f, cfg, source="pose")
            assert not np.array_equal(pa.image, pb.image)  # the precise pose does enter that one
    with pytest.raises(NavvizError, match="no offset"):
        frame_instruction(a, al_a, 3, source="gps_only", offset=Offset(1.0, 0.0, 0.0))


def test_gps_only_sits_at_the_latest_fix_and_faces_along_the_drive(tiny_session: Path) -> None:
    s = Session.open(tiny_session)
    al = align_session(s)
    rp = InstructionRenderer.for_session(s, al.settings).route
    for f in (0, 7, 19):
        xy, heading = gps_only_pose(s, f, rp)
        k = np.searchsorted(s.gps_stamp_s, s.frame_stamp_s[f], side="right") - 1
        np.testing.assert_array_equal(xy, s.gps_enu_m[max(k, 0)])  # never a fix from the future
        assert abs(heading) < np.radians(25)  # the drive goes east
