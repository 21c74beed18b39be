"""``navviz map --map/--map-world/--map-crs`` and ``navviz route --from``: the new map sits where
pyproj says, the route keeps its place on the ground, and a saved alignment is marked stale."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pyproj
import pytest

from navviz.cli import main
from navviz.maps.geodesy import LocalFrame
from navviz.route import align_session, load_alignment, read_alignment
from navviz.session import Session, summary

UTM = "EPSG:32651"  # UTM zone 51N: the tiny session's origin (30 N, 120 E) lies in it


def _utm_map(tmp_path, session: Session, px_m: float = 0.25):
    """A PNG north-up in UTM with a red dot on the drive's first pose; returns (png, pgw, dot lat/lon)."""
    frame = LocalFrame(*session.manifest.georef.origin_lat_lon)
    to_utm = pyproj.Transformer.from_crs("EPSG:4326", UTM, always_xy=True)
    dot_ll = frame.to_lat_lon(np.asarray(session.poses_xyz_yaw[:1, :2]))[0]
    e, n = to_utm.transform(dot_ll[1], dot_ll[0])
    h, w = 200, 320
    col, row = 40, 100  # the dot's pixel (centre)
    img = np.full((h, w, 3), 240, np.uint8)
    img[row, col] = (0, 0, 255)  # BGR red
    png, pgw = tmp_path / "map.png", tmp_path / "map.pgw"
    cv2.imwrite(str(png), img)
    pgw.write_text(f"{px_m}\n0.0\n0.0\n{-px_m}\n{e - col * px_m}\n{n + row * px_m}\n")
    return png, pgw, dot_ll, (col + 0.5, row + 0.5)


def test_map_placed_by_world_file(tiny_session, tmp_path, capsys):
    s = Session.open(tiny_session)
    route_world = s.manifest.georef.px_to_world(s.route.points_px)
    png, pgw, dot_ll, dot_px = _utm_map(tmp_path, s)
    assert main(["map", str(tiny_session), "--map", str(png), "--map-world", str(pgw), "--map-crs", UTM]) == 0
    t = Session.open(tiny_session)
    frame = LocalFrame(*t.manifest.georef.origin_lat_lon)
    got_px = t.manifest.georef.world_to_px(frame.to_enu(dot_ll[None]))[0]
    assert np.abs(got_px - dot_px).max() < 0.02  # the dot's pixel centre, in navviz's corner convention
    assert tuple(t.map_image[int(dot_px[1]), int(dot_px[0])]) == (255, 0, 0)
    assert abs(t.manifest.georef.metres_per_px - 0.25) < 1e-3
    np.testing.assert_allclose(t.manifest.georef.px_to_world(t.route.points_px), route_world, atol=1e-6)
    assert t.manifest.provenance.params["map"]["crs"] == UTM


def test_map_that_misses_the_drive_is_refused(tiny_session, tmp_path, capsys):
    s = Session.open(tiny_session)
    png, pgw, _, _ = _utm_map(tmp_path, s)
    vals = pgw.read_text().split()
    vals[4] = str(float(vals[4]) + 5000.0)  # 5 km east
    pgw.write_text("\n".join(vals))
    assert main(["map", str(tiny_session), "--map", str(png), "--map-world", str(pgw), "--map-crs", UTM]) == 1
    assert "does not cover the drive" in capsys.readouterr().err
    assert main(["map", str(tiny_session), "--map", str(png), "--map-world", str(pgw), "--map-crs", "EPSG:0"]) == 1
    assert "EPSG:0" in capsys.readouterr().err


def test_changed_route_marks_the_alignment_stale(tiny_session, tmp_path, capsys):
    assert main(["align", str(tiny_session)]) == 0
    saved, rev = read_alignment(tiny_session)
    assert summary(Session.open(tiny_session))["alignment"]["stale"] == []
    s = Session.open(tiny_session)
    frame = LocalFrame(*s.manifest.georef.origin_lat_lon)
    xy = np.stack([np.linspace(-5, 40, 30), np.full(30, 3.0)], 1)  # 3 m left of the old route, longer
    route = tmp_path / "r.geojson"
    route.write_text(json.dumps({"type": "LineString", "coordinates": frame.to_lat_lon(xy)[:, ::-1].tolist()}))
    capsys.readouterr()
    assert main(["route", str(tiny_session), "--from", str(route)]) == 0
    assert "marked stale" in capsys.readouterr().out
    assert main(["info", str(tiny_session)]) == 0
    assert "alignment  STALE" in capsys.readouterr().out and "r.geojson" in summary(Session.open(tiny_session))[
        "alignment"]["stale"][0]["reason"]
    # the stale solve is not used: load_alignment re-solves against the new route
    al, rev2 = load_alignment(tiny_session)
    fresh = align_session(Session.open(tiny_session))
    assert rev2 == rev
    np.testing.assert_allclose(al.xy_m, fresh.xy_m)
    assert np.abs(al.xy_m[:, 1] - 3.0).max() < 1e-6 and np.abs(saved.xy_m[:, 1]).max() < 1e-6
    assert main(["align", str(tiny_session)]) == 0
    capsys.readouterr()
    assert main(["info", str(tiny_session)]) == 0
    assert "alignment  saved, current" in capsys.readouterr().out


@pytest.mark.parametrize("argv,msg", [
    (["--map", "m.png"], "go together"),
    ([], "give --map"),
])
def test_map_flags_go_together(tiny_session, capsys, argv, msg):
    assert main(["map", str(tiny_session), *argv]) == 1
    assert msg in capsys.readouterr().err
