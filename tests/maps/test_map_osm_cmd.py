"""``navviz map SESSION --osm FILE``: the map, georef and road graph land in the session; bad
files are one line naming the file, exit 1, and nothing in the session changes."""

from __future__ import annotations

import numpy as np
import pytest
from factories import write_tiny_session

from navviz.cli import main
from navviz.maps.geodesy import LocalFrame
from navviz.maps.osm import NewWay, write_osm
from navviz.maps.roadgraph import load_road_graph
from navviz.session import Session
from navviz.session import layout as L


def write_roads(path, frame: LocalFrame, lines: list[list[tuple[float, float]]]):
    ids: dict[tuple[float, float], int] = {}
    ways = [NewWay([ids.setdefault(p, len(ids) + 1) for p in line], {"highway": "residential"}) for line in lines]
    ll = frame.to_lat_lon(np.array(list(ids), float))
    return write_osm(path, {i: tuple(ll[k]) for k, i in enumerate(ids.values())}, ways)


@pytest.fixture
def tiny(tmp_path):
    return write_tiny_session(tmp_path / "tiny", frames=40)


def test_osm_map_lands_in_the_session(tiny, tmp_path, capsys):
    s = Session.open(tiny)
    route_world = s.manifest.georef.px_to_world(s.route.points_px)
    frame = LocalFrame(*s.manifest.georef.origin_lat_lon)
    osm = write_roads(tmp_path / "here.osm", frame, [[(-50.0, 0.0), (30.0, 0.0), (90.0, 0.0)], [(30.0, 0.0), (30.0, 60.0)]])
    assert main(["map", str(tiny), "--osm", str(osm), "--px-per-m", "4"]) == 0
    assert "1 junctions" in capsys.readouterr().out
    t = Session.open(tiny)
    assert t.manifest.georef.metres_per_px == pytest.approx(0.25)
    np.testing.assert_allclose(t.manifest.georef.px_to_world(t.route.points_px), route_world, atol=1e-9)
    np.testing.assert_allclose(load_road_graph(tiny).junctions_xy_m, [[30.0, 0.0]], atol=0.01)
    uv = np.round(t.manifest.georef.world_to_px(np.array([[10.0, 0.0]]))).astype(int)[0]
    assert tuple(t.map_image[uv[1], uv[0]]) == (255, 255, 255)  # the road under the drive


@pytest.mark.parametrize("case, problem", [
    ("malformed", "malformed OpenStreetMap data"),
    ("far", "no roads near the drive"),
    ("no_roads", "no roads"),
    ("suffix", "not an OpenStreetMap file"),
])
def test_bad_osm_changes_nothing(tiny, tmp_path, capsys, case, problem):
    s = Session.open(tiny)
    frame = LocalFrame(*s.manifest.georef.origin_lat_lon)
    if case == "malformed":
        f = tmp_path / "bad.osm"
        f.write_text("<osm version='0.6'><way id='1'><nd ref='1'/>")
    elif case == "far":
        f = write_roads(tmp_path / "far.osm", frame, [[(5000.0, 0.0), (5100.0, 0.0)]])
    elif case == "no_roads":
        f = tmp_path / "lake.osm"
        ll = frame.to_lat_lon(np.array([[0.0, 5.0], [10.0, 5.0], [10.0, 9.0]]))
        write_osm(f, {k + 1: tuple(v) for k, v in enumerate(ll)}, [NewWay([1, 2, 3, 1], {"natural": "water"})])
    else:
        f = tmp_path / "map.txt"
        f.write_text("x")
    before = {p: (tiny / p).read_bytes() for p in (L.MAP_IMAGE, L.MANIFEST, L.ROUTE)}
    assert main(["map", str(tiny), "--osm", str(f)]) == 1
    err = capsys.readouterr().err.strip()
    assert str(f) in err and problem in err and "\n" not in err
    assert {p: (tiny / p).read_bytes() for p in before} == before and load_road_graph(tiny) is None
