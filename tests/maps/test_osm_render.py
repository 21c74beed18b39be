"""An OSM file written with osmium's writer renders to a map whose road pixels lie under its ways."""

from __future__ import annotations

import numpy as np
import pytest
from osm_fixtures import TOWN, to_xy, write_town

from navviz.maps.osm import MapError, read_osm
from navviz.maps.osmmap import osm_map
from navviz.maps.render import LANE_M, PALETTES, MapCanvas, render_map
from navviz.session import Georef

K = 2.0  # px per metre
WEB = PALETTES["web"]


@pytest.fixture(scope="module")
def town(tmp_path_factory):
    path = write_town(tmp_path_factory.mktemp("osm") / "town.osm")
    osm = read_osm(path)
    canvas = MapCanvas.around(np.array([-40.0, -120.0]), np.array([240.0, 160.0]), K)
    return osm, canvas, render_map(osm, to_xy, canvas), Georef(canvas.world_from_map_px, (0.0, 0.0))


def _colour_at(img: np.ndarray, georef: Georef, xy_m: np.ndarray) -> np.ndarray:
    uv = np.floor(georef.world_to_px(np.asarray(xy_m, float).reshape(-1, 2))).astype(int)
    return img[uv[:, 1], uv[:, 0]]


def _is(c: np.ndarray, rgb: tuple[int, int, int]) -> np.ndarray:
    return np.all(c == np.array(rgb), axis=-1)


def _dense(points: list[tuple[float, float]], step_m: float = 0.5) -> np.ndarray:
    p = np.asarray(points, float)
    return np.concatenate([np.linspace(a, b, int(np.linalg.norm(b - a) / step_m) + 1) for a, b in zip(p[:-1], p[1:])])


def test_the_file_reads_back_with_every_way_and_tag(town):
    osm = town[0]
    assert len(osm.ways) == len(TOWN)
    assert sorted(w.tags.get("highway", "") for w in osm.ways).count("primary") == 1
    main = next(w for w in osm.ways if w.tags.get("highway") == "primary")
    np.testing.assert_allclose(to_xy(main.lat_lon), np.array(TOWN["main"][0]), atol=0.01)


@pytest.mark.parametrize("name", ["main", "north", "east"])
def test_road_pixels_lie_under_the_roads(town, name):
    _, _, img, georef = town
    on_road = _is(_colour_at(img, georef, _dense(TOWN[name][0])), WEB.road)
    assert on_road.mean() == 1.0


def test_roads_are_as_wide_as_their_tags_and_outlined(town):
    _, _, img, georef = town
    # a cut across the main road (width tag 12 m) at x = 30 and across the north road (lanes = 1) at y = 90
    for centre, axis, width in (((30.0, 0.0), 1, 12.0), ((100.0, 90.0), 0, LANE_M)):
        t = np.arange(-15.0, 15.0, 1.0 / K) + 0.25
        pts = np.tile(np.array(centre), (len(t), 1))
        pts[:, axis] += t
        c = _colour_at(img, georef, pts)
        road = _is(c, WEB.road)
        assert abs(road.sum() / K - width) <= 1.0 / K + 1e-9, (width, road.sum() / K)
        edges = np.flatnonzero(np.diff(road.astype(int)))
        assert _is(c[edges[0]], WEB.casing) and _is(c[edges[-1] + 1], WEB.casing)  # the outline both sides
        assert _is(c[0], WEB.ground) and _is(c[-1], WEB.ground)  # roads light on the darker ground


def test_no_road_pixels_away_from_the_roads(town):
    _, canvas, img, georef = town
    road = _is(img, WEB.road)
    v, u = np.nonzero(road)
    xy = georef.px_to_world(np.stack([u + 0.5, v + 0.5], 1))
    d = np.full(len(xy), np.inf)
    for name, half in (("main", 6.0), ("north", LANE_M / 2), ("east", 3.5)):
        line = _dense(TOWN[name][0], 0.25)
        dd = np.min(np.linalg.norm(xy[:, None, :] - line[None, ::4], axis=2), axis=1) - half
        d = np.minimum(d, dd)
    assert d.max() <= 1.2  # every road pixel within a pixel or so of a road's edge
    assert 0.5 < WEB.road[0] / 255 and int(np.mean(WEB.ground)) < int(np.mean(WEB.road))


@pytest.mark.parametrize("name, colour", [("house", WEB.building), ("lake", WEB.water), ("park", WEB.green),
                                          ("lot", WEB.parking)])
def test_areas_are_filled_with_their_colour(town, name, colour):
    _, _, img, georef = town
    ring = np.array(TOWN[name][0][:4], float)
    inner = ring.mean(0) + 0.6 * (ring - ring.mean(0))
    assert _is(_colour_at(img, georef, np.concatenate([inner, ring.mean(0)[None]])), colour).all()


def test_footway_is_drawn_but_not_as_road(town):
    _, _, img, georef = town
    c = _colour_at(img, georef, _dense(TOWN["walk"][0])[2:-2])
    assert _is(c, WEB.footway).mean() > 0.95


def test_the_road_graph_has_the_t_junction_and_not_the_bend(town):
    osm = town[0]
    m = osm_map(osm, to_xy, np.array([[0.0, 0.0], [200.0, 120.0]]))
    np.testing.assert_allclose(m.graph.junctions_xy_m, [[100.0, 0.0]], atol=0.01)
    arms = np.sort(np.degrees(m.graph.arms_rad(m.graph.junctions[0])) % 360.0)  # west, east, north
    np.testing.assert_allclose(arms, [0.0, 90.0, 180.0], atol=0.5)
    assert len(m.graph.edges) == 4  # main split at the junction, north, east
    q, d = m.graph.nearest_on_roads(np.array([[40.0, 7.0]]))
    np.testing.assert_allclose(q, [[40.0, 0.0]], atol=1e-6)
    assert d[0] == pytest.approx(7.0)


def test_pbf_reads_the_same_ways(tmp_path, town):
    pbf = read_osm(write_town(tmp_path / "town.osm.pbf"))
    assert sorted(map(str, (w.tags for w in pbf.ways))) == sorted(map(str, (w.tags for w in town[0].ways)))


@pytest.mark.parametrize("text, problem", [
    ("<osm version='0.6'><node id='1' lat='48' lon='11'/><way id='2'><nd ref='1'/>", "malformed"),
    ("not xml at all", "malformed"),
    ("<osm version='0.6'></osm>", "no ways"),
])
def test_malformed_osm_is_one_error_naming_the_file(tmp_path, text, problem):
    p = tmp_path / "bad.osm"
    p.write_text(text)
    with pytest.raises(MapError, match=problem) as e:
        read_osm(p)
    assert str(p) in str(e.value) and "\n" not in str(e.value)


def test_a_drive_far_from_every_road_is_refused(town):
    with pytest.raises(MapError, match="no roads near the drive"):
        osm_map(town[0], to_xy, np.array([[5000.0, 5000.0], [5100.0, 5000.0]]))


def test_a_file_without_roads_is_refused(tmp_path):
    osm = read_osm(write_town(tmp_path / "houses.osm", {"house": TOWN["house"]}))
    with pytest.raises(MapError, match="no roads"):
        osm_map(osm, to_xy, np.array([[130.0, 30.0], [170.0, 60.0]]))
