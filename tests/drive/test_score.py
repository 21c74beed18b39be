"""The benchmark figures on hand-made trajectories (no simulator)."""

from __future__ import annotations

import numpy as np
import pytest

from navviz.drive.score import StepTruth, contacts, footprint, left_of_centre, score_trace
from navviz.session import classes as C
from navviz.sim.boxes import Boxes
from navviz.sim.roads import LANE_OFFSET_M

DT = 0.1


def straight(n: int, v: float = 5.0, s0: float = 0.0, **flags) -> list[StepTruth]:
    """A vehicle driving east along y = 0 at ``v`` m/s, progress = x."""
    out = []
    for i in range(n):
        x = s0 + v * DT * i
        out.append(StepTruth(i * DT, (x, 0.0), 0.0, v, x, 0.0, False, False, frozenset(), None))
    return out


def with_(steps: list[StepTruth], idx, **kw) -> list[StepTruth]:
    from dataclasses import replace

    return [replace(st, **kw) if i in idx else st for i, st in enumerate(steps)]


def test_full_route_without_incidents() -> None:
    steps = straight(201)  # 0 .. 100 m
    s = score_trace(steps, 0.0, 100.0, DT)
    assert s.completion_pct == pytest.approx(100.0)
    assert s.completed and s.interventions == 0 and s.wrong_turns == 0
    assert s.driven_km == pytest.approx(0.1)
    assert s.mean_speed_mps == pytest.approx(5.0)
    assert s.off_road_s == 0 and s.left_of_centre_s == 0
    assert s.interventions_per_km == 0


def test_stopping_half_way_completes_half() -> None:
    s = score_trace(straight(101), 0.0, 100.0, DT)  # reaches 50 m
    assert s.completion_pct == pytest.approx(50.0)
    assert not s.completed


def test_an_intervention_skips_metres_that_do_not_count() -> None:
    # drive 0..40 m, wrong turn, put back at 55 m, drive on to 100 m
    a = straight(81)
    a = with_(a, {80}, reset="wrong_turn")
    b = straight(91, s0=55.0)
    b = [StepTruth(st.t_s + 8.1, st.xy_m, st.yaw_rad, st.v_mps, st.s_m, 0.0, False, False, frozenset()) for st in b]
    s = score_trace(a + b, 0.0, 100.0, DT)
    assert s.completion_pct == pytest.approx(85.0)  # 40 + 45 of 100 m
    assert not s.completed
    assert s.interventions == 1 and s.wrong_turns == 1
    assert s.driven_km == pytest.approx(0.085)  # the jump 40 -> 55 m is not driven
    assert s.interventions_per_km == pytest.approx(1 / 0.085)


def test_a_lasting_contact_counts_once_and_each_kind_apart() -> None:
    steps = straight(50)
    ped, car = ("pedestrian", 7), ("vehicle", 3)
    steps = with_(steps, set(range(10, 20)), touching=frozenset({ped}))
    steps = with_(steps, set(range(30, 32)), touching=frozenset({car}))
    steps = with_(steps, {40}, touching=frozenset({ped}))  # the same pedestrian again, later: a new collision
    s = score_trace(steps, 0.0, 100.0, DT)
    assert (s.collisions_vehicle, s.collisions_pedestrian, s.collisions_building) == (1, 2, 0)


def test_off_road_and_left_of_centre_time() -> None:
    steps = with_(straight(100), set(range(20, 35)), off_road=True)
    steps = with_(steps, set(range(50, 75)), left_of_centre=True)
    s = score_trace(steps, 0.0, 100.0, DT)
    assert s.off_road_s == pytest.approx(1.5)
    assert s.left_of_centre_s == pytest.approx(2.5)


def test_left_of_centre_only_over_the_centre_line_and_outside_junctions() -> None:
    assert not left_of_centre(0.5, False)
    assert left_of_centre(LANE_OFFSET_M + 0.1, False)
    assert not left_of_centre(LANE_OFFSET_M + 0.1, True)
    assert not left_of_centre(-3.0, False)  # right of the lane: off-road maybe, not in the other lane


def _box(xy, half_lw, cls, inst, z=(0.0, 1.7)) -> Boxes:
    return Boxes(np.array([xy], float), np.array([z], float), np.array([half_lw], float), np.zeros(1),
                 np.array([cls], np.uint8), np.array([inst], np.int32), np.zeros((1, 3), np.float32))


def test_contacts_by_kind_and_the_car_footprint() -> None:
    foot = footprint(np.zeros(2), 0.0)  # rear axle at the origin: the box spans x -0.85 .. 3.65, |y| <= 0.9
    assert foot[:, 0].min() == pytest.approx(-0.85) and foot[:, 0].max() == pytest.approx(3.65)
    boxes = Boxes.concat([
        _box((3.8, 0.0), (0.22, 0.28), C.PEDESTRIAN, 11),  # touches the front bumper
        _box((0.0, 2.0), (2.0, 0.9), C.PARKED_CAR, 12),  # 0.2 m clear on the left
        _box((1.0, -1.5), (5.0, 1.0), C.BUILDING, 13),  # overlaps the right side
        _box((1.0, 0.0), (2.0, 2.0), C.TREE, 14, z=(2.5, 6.0)),  # a crown above the car
    ])
    assert contacts(foot, boxes) == {("pedestrian", 11), ("building", 13)}
