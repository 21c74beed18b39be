"""``navviz route``: routes from CSV and from the drive, export, re-alignment with pins, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from factories import write_tiny_session

from navviz.cli import main
from navviz.maps.geodesy import enu_to_lat_lon, lat_lon_to_enu
from navviz.route import read_alignment, save_alignment, session_route_points
from navviz.route.align import AlignSettings, Pin, align_session
from navviz.route.drawn import (
    RouteConflict,
    drawn_route_from_world,
    realign,
    route_history,
    route_revision,
    save_route,
)
from navviz.session import Session
from navviz.session import layout as L


@pytest.fixture
def tiny(tmp_path):
    return write_tiny_session(tmp_path / "tiny", frames=40)


def world_route(folder: Path) -> np.ndarray:
    s = Session.open(folder)
    return s.manifest.georef.px_to_world(s.route.points_px)


def assert_on_polyline(xy: np.ndarray, line: list, spacing_m: float = 5.0) -> None:
    """The route runs along ``line`` from its start to its end, a vertex every <= ``spacing_m``."""
    line = np.asarray(line, float)
    np.testing.assert_allclose(xy[[0, -1]], line[[0, -1]], atol=1e-6)
    a, d = line[:-1], np.diff(line, axis=0)
    t = np.clip(((xy[:, None] - a[None]) * d[None]).sum(2) / (d**2).sum(1)[None], 0, 1)
    dist = np.linalg.norm(a[None] + t[..., None] * d[None] - xy[:, None], axis=2).min(1)
    assert dist.max() < 1e-6 and np.linalg.norm(np.diff(xy, axis=0), axis=1).max() <= spacing_m + 1e-9


def test_route_from_csv_is_saved_with_history_and_realigned(tiny, tmp_path, capsys):
    csv = tmp_path / "r.csv"
    csv.write_text("x_m,y_m\n-5,1\n10,1\n25,1.5\n")
    assert main(["route", str(tiny), "--from", str(csv), "--align"]) == 0
    assert_on_polyline(world_route(tiny), [[-5, 1], [10, 1], [25, 1.5]])
    assert route_revision(tiny) == 1 and route_history(tiny) == [0, 1]
    al, _ = read_alignment(tiny)
    route = world_route(tiny)  # the aligned positions lie on the new route (its 2 m chords: within 1 cm)
    a, d = route[:-1], np.diff(route, axis=0)
    t = np.clip(((al.xy_m[:, None] - a[None]) * d[None]).sum(2) / (d**2).sum(1)[None], 0, 1)
    assert np.linalg.norm(a[None] + t[..., None] * d[None] - al.xy_m[:, None], axis=2).min(1).max() < 0.01
    assert "re-aligned" in capsys.readouterr().out


def test_lat_lon_csv_and_gpx_export_agree(tiny, tmp_path):
    origin = Session.open(tiny).manifest.georef.origin_lat_lon
    ll = enu_to_lat_lon(np.array([[-5.0, 0.0], [12.0, 2.0], [30.0, 2.0]]), origin)
    csv = tmp_path / "ll.csv"
    csv.write_text("lon,lat\n" + "\n".join(f"{float(b)!r},{float(a)!r}" for a, b in ll))
    gpx = tmp_path / "out.gpx"
    assert main(["route", str(tiny), "--from", str(csv), "--to", str(gpx)]) == 0
    assert_on_polyline(world_route(tiny), [[-5, 0], [12, 2], [30, 2]])
    got = [[float(v) for v in line.split('"')[1:4:2]] for line in gpx.read_text().splitlines() if "<rtept" in line]
    np.testing.assert_allclose(lat_lon_to_enu(np.array(got), origin), world_route(tiny), atol=1e-4)


def test_route_from_trajectory_follows_the_drive(tiny):
    assert main(["route", str(tiny), "--from-trajectory", "--noise", "0"]) == 0
    xy = world_route(tiny)
    drive = Session.open(tiny).poses_xyz_yaw[:, :2]
    assert np.abs(xy[:, 1]).max() < 1e-9 and xy[0, 0] == pytest.approx(drive[0, 0]) and xy[-1, 0] == pytest.approx(drive[-1, 0])


@pytest.mark.parametrize("name, text, problem", [
    ("one.csv", "x_m,y_m\n1,0\n", "at least 2 points"),
    ("dup.csv", "x_m,y_m\n1,0\n1,0\n", "zero length"),
    ("far.csv", "x_m,y_m\n0,0\n500,0\n", "outside the map"),
    ("bad.csv", "x_m,y_m\n0,0\n1,zz\n", "line 3"),
    ("r.kml", "<kml/>", "unknown route file type"),
])
def test_bad_route_files_change_nothing(tiny, tmp_path, capsys, name, text, problem):
    before = (tiny / L.ROUTE).read_bytes()
    f = tmp_path / name
    f.write_text(text)
    assert main(["route", str(tiny), "--from", str(f)]) == 1
    err = capsys.readouterr().err.strip()
    assert str(f) in err and problem in err and "\n" not in err
    assert (tiny / L.ROUTE).read_bytes() == before and not (tiny / "route.history").exists()


def test_a_stale_save_is_a_conflict_and_overwrites_nothing(tiny):
    s = Session.open(tiny)
    route = drawn_route_from_world(np.array([[0.0, 0], [20, 0]]), s.manifest.georef, s.map_image.shape[:2], "t")
    assert save_route(tiny, route, 0) == 1  # tab A
    on_disk = (tiny / L.ROUTE).read_bytes()
    with pytest.raises(RouteConflict, match="revision is 1, expected 0"):
        save_route(tiny, route, 0)  # tab B, loaded before A saved
    assert (tiny / L.ROUTE).read_bytes() == on_disk and route_history(tiny) == [0, 1]


def test_realign_keeps_pins_that_still_fit_and_drops_the_others(tiny):
    s = Session.open(tiny)
    settings = AlignSettings()
    old = session_route_points(s, settings)
    pins = (Pin(5, 3), Pin(30, 12))  # route points at 6 m and 24 m
    save_alignment(tiny, align_session(s, pins, settings), 0)
    # a new route that keeps 0..18 m and turns north there, 6 m from the second pin
    new = drawn_route_from_world(np.array([[0.0, 0], [10, 0], [18, 0], [18, 15], [40, 15]]), s.manifest.georef,
                                 s.map_image.shape[:2], "t")
    save_route(tiny, new, route_revision(tiny))
    r = realign(tiny, read_alignment(tiny)[0].pins, old, settings)
    assert [(p.frame, p.route_index) for p in r.kept] == [(5, 3)]
    assert [(p.frame, p.route_index) for p in r.dropped] == [(30, 12)]
    assert r.alignment.pins == r.kept
    data = json.loads((tiny / L.ROUTE).read_text())
    assert data["revision"] == 1 and data["previous"] == 0
