"""Instruction crops: geometry, offsets, fakes at junctions, levels, session frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from navviz.errors import NavvizError
from navviz.route import (
    InstructionConfig,
    InstructionRenderer,
    Offset,
    RoutePoints,
    align_session,
    frame_instruction,
    route_points,
    sample_offset,
)
from navviz.session import DrawnRoute, Georef, HeadingLabel, Session

BG, ROAD = (238, 234, 226), (255, 255, 255)
GEOREF = Georef(np.array([[0.25, 0.0, -50.0], [0.0, -0.25, 50.0]]), (30.0, 120.0))  # 0.25 m/px, 100 m square


def crossroad_map() -> np.ndarray:
    """A 100 m x 100 m web-style map: 8 m wide roads north-south and east-west crossing at (0, 0)."""
    m = np.zeros((400, 400, 3), np.uint8)
    m[:] = BG
    m[:, 184:216] = ROAD
    m[184:216, :] = ROAD
    return m


def north_route() -> RoutePoints:
    """The drawn route runs north along the north-south road, x = 0."""
    drawn = DrawnRoute(np.array([[200.0, 396.0], [200.0, 4.0]]), (HeadingLabel(0, 1, np.pi / 2),))
    return route_points(drawn, GEOREF, 2.0)


def red_mask(img: np.ndarray) -> np.ndarray:
    return (img[:, :, 0] > 180) & (img[:, :, 1] < 120) & (img[:, :, 2] < 120)


CFG = InstructionConfig(vehicle_radius_px=0)
K = CFG.px_per_m
CX, CY = (CFG.size_px - 1) / 2, CFG.vehicle_row_frac * (CFG.size_px - 1)


def s_at(route: RoutePoints, y: float) -> float:
    return float(y - route.xy_m[0, 1])


def test_a_world_point_lands_on_the_predicted_pixel() -> None:
    route, r = north_route(), InstructionRenderer(crossroad_map(), GEOREF, north_route(), CFG)
    inst = r.render(np.array([0.0, -8.0]), np.pi / 2, s_at(route, -8.0))
    M = inst.out_from_world
    np.testing.assert_allclose(M @ [0.0, -8.0 + 5.0, 1.0], [CX, CY - 5.0 * K], atol=1e-9)  # 5 m ahead: up
    np.testing.assert_allclose(M @ [-3.0, -8.0, 1.0], [CX - 3.0 * K, CY], atol=1e-9)  # 3 m west: left
    img = inst.image
    # the crossroad (world y in [-4, 4]) is 4..12 m ahead: road colour far to the side there only
    assert tuple(img[int(CY - 8 * K), 5]) == ROAD and tuple(img[int(CY - 1 * K), 5]) == BG
    assert tuple(img[int(CY - 3.5 * K), 5]) == BG and tuple(img[int(CY - 4.5 * K), 5]) == ROAD
    # the drawn route runs up the middle column from the vehicle
    cols = np.flatnonzero(red_mask(img)[int(CY - 5 * K)])
    assert abs(cols.mean() - CX) < 0.6 and not red_mask(img)[int(CY + 2 * K)].any()


def test_crop_matches_the_map_for_any_heading() -> None:
    map_rgb, rng = crossroad_map(), np.random.default_rng(0)
    r = InstructionRenderer(map_rgb, GEOREF, north_route(), InstructionConfig(route_width_px=1, vehicle_radius_px=0))
    for heading in (0.3, 2.0, -2.5):
        inst = r.render(np.array([-6.0, 3.0]), heading, 1e9)  # route start past the end: only a dot
        M = np.vstack([inst.out_from_world, [0, 0, 1]])
        inv = np.linalg.inv(M)
        for _ in range(200):
            col, row = rng.uniform(10, CFG.size_px - 10, 2)
            xy = (inv @ [col, row, 1.0])[:2]
            u, v = GEOREF.world_to_px(xy[None])[0]
            ui, vi = int(round(u)), int(round(v))
            patch = map_rgb[vi - 2:vi + 3, ui - 2:ui + 3].reshape(-1, 3)
            if (patch == patch[0]).all():  # inside a uniform area: the crop shows that colour
                assert tuple(inst.image[int(round(row)), int(round(col))]) == tuple(patch[0])


def red_col(img: np.ndarray, row: float) -> float:
    return float(np.flatnonzero(red_mask(img)[int(round(row))]).mean())


def test_offsets_move_the_route_line_by_the_expected_pixels() -> None:
    route = north_route()
    r = InstructionRenderer(crossroad_map(), GEOREF, route, CFG)
    from navviz.route import apply_offset

    base = r.render(np.array([0.0, -30.0]), np.pi / 2, s_at(route, -30.0))
    c, h = apply_offset(np.array([0.0, -30.0]), np.pi / 2, Offset(lateral_m=1.0))
    left = r.render(c, h, s_at(route, -30.0))  # crop moved 1 m left: the route appears K px right
    assert abs(red_col(left.image, CY - 6 * K) - red_col(base.image, CY - 6 * K) - K) < 0.75
    c, h = apply_offset(np.array([0.0, -30.0]), np.pi / 2, Offset(longitudinal_m=2.0))
    ahead = r.render(c, h, s_at(route, -30.0))  # crop moved 2 m ahead: the route starts 2 K px lower
    first_row = lambda img: np.flatnonzero(red_mask(img).any(axis=1)).max()  # noqa: E731
    assert abs(first_row(ahead.image) - first_row(base.image) - 2 * K) <= 1.5
    c, h = apply_offset(np.array([0.0, -30.0]), np.pi / 2, Offset(yaw_rad=np.deg2rad(10)))
    turned = r.render(c, h, s_at(route, -30.0))  # crop turned left: the route leans right going up
    d = red_col(turned.image, CY - 10 * K) - red_col(turned.image, CY - 2 * K)
    assert abs(d - 8 * K * np.tan(np.deg2rad(10))) < 1.5


@pytest.mark.parametrize("fake", ["straight", "left", "right"])
def test_fakes_turn_the_way_they_say_at_the_junction(fake: str) -> None:
    route = north_route()
    r = InstructionRenderer(crossroad_map(), GEOREF, route, CFG)
    inst = r.render(np.array([0.0, -8.0]), np.pi / 2, s_at(route, -8.0), fake=fake)
    red = red_mask(inst.image)
    left_part, right_part = red[:, : int(CX - 3 * K)].any(), red[:, int(CX + 3 * K):].any()
    top_part = red[: int(CY - 9 * K)].any()
    assert (left_part, right_part, top_part) == {"straight": (False, False, True), "left": (True, False, False),
                                                 "right": (False, True, False)}[fake]
    if fake != "straight":
        assert inst.junction is not None and abs(inst.junction.distance_m - 8.0) < 1.0
        assert inst.junction.left and inst.junction.right
        rows = np.flatnonzero(red[:, 5 if fake == "left" else -5])
        assert abs(rows.mean() - (CY - 8 * K)) < 2.0  # the turn follows the cross road's centre


def test_fake_turn_without_a_junction_in_view_uses_the_default_distance() -> None:
    route = north_route()
    r = InstructionRenderer(crossroad_map(), GEOREF, route, CFG)
    inst = r.render(np.array([0.0, -40.0]), np.pi / 2, s_at(route, -40.0), fake="left")
    assert inst.junction is None
    rows = np.flatnonzero(red_mask(inst.image)[:, 5])
    assert abs(rows.mean() - (CY - CFG.default_turn_m * K)) < 2.0


def test_levels_are_the_papers_fractions_of_the_image_size() -> None:
    cfg, rng = InstructionConfig(), np.random.default_rng(0)
    assert cfg.level_range_m("hard") == pytest.approx((0.12 * 22.0, 0.18 * 22.0))
    for level, (lo, hi) in (("minor", (0, 0.06)), ("moderate", (0.06, 0.12)), ("hard", (0.12, 0.18))):
        r = [np.hypot(o.lateral_m, o.longitudinal_m) for o in (sample_offset(level, rng) for _ in range(200))]
        assert lo * cfg.extent_m <= min(r) and max(r) <= hi * cfg.extent_m
    with pytest.raises(NavvizError, match="unknown offset level"):
        sample_offset("extreme", rng)


def test_frame_instruction_on_a_session(tiny_session: Path) -> None:
    session = Session.open(tiny_session)
    al = align_session(session)
    for source in ("pose", "gps"):
        inst = frame_instruction(session, al, 7, source=source, offset=Offset(1.0, 0.5, 0.1), fake=None)
        assert inst.image.shape == (256, 256, 3) and inst.image.dtype == np.uint8
        assert red_mask(inst.image).sum() > 100
    with pytest.raises(NavvizError, match="unknown fake"):
        frame_instruction(session, al, 0, fake="uturn")


def test_a_t_junction_to_the_right_only() -> None:
    map_rgb = crossroad_map()
    map_rgb[184:216, :184] = BG  # remove the west arm: a T-junction with the road going east
    route = north_route()
    r = InstructionRenderer(map_rgb, GEOREF, route, CFG)
    inst = r.render(np.array([0.0, -8.0]), np.pi / 2, s_at(route, -8.0), fake="right")
    assert inst.junction is not None and inst.junction.right and not inst.junction.left
    assert abs(inst.junction.distance_m - 8.0) < 1.0
