"""Route CSV parsing (hypothesis), GPX / GeoJSON export, the hand-drawing model, heading labels."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from navviz.errors import MapError
from navviz.maps.handdrawn import route_from_trajectory
from navviz.maps.routefile import straight_runs
from navviz.maps.routeio import gpx_text, parse_route_csv, write_route_file

lat = st.floats(-89.9, 89.9, allow_nan=False)
lon = st.floats(-179.9, 179.9, allow_nan=False)
points = st.lists(st.tuples(lat, lon), min_size=2, max_size=40)


@given(points, st.sampled_from([("lat", "lon"), ("latitude", "longitude"), ("lon", "lat"), ("Lat", "Lng")]),
       st.booleans())
@settings(max_examples=60, deadline=None)
def test_csv_lat_lon_round_trips_in_any_column_order(pts, names, comments):
    first_is_lat = names[0].lower().startswith("lat")
    lines = [f"{names[0]},{names[1]},note"]
    for la, lo in pts:
        a, b = (la, lo) if first_is_lat else (lo, la)
        lines.append(f"{a!r},{b!r},x")
        if comments:
            lines += ["", "# a comment"]
    got = parse_route_csv("\n".join(lines) + "\n")
    assert got.xy_m is None
    np.testing.assert_array_equal(got.lat_lon, np.array(pts))


@given(st.lists(st.tuples(st.floats(-1e5, 1e5), st.floats(-1e5, 1e5)), min_size=2, max_size=30))
@settings(max_examples=40, deadline=None)
def test_csv_local_metres(pts):
    text = "x_m,y_m\n" + "\n".join(f"{x!r},{y!r}" for x, y in pts)
    got = parse_route_csv(text)
    assert got.lat_lon is None
    np.testing.assert_array_equal(got.xy_m, np.array(pts))


@given(st.text(max_size=200))
@settings(max_examples=150, deadline=None)
def test_any_text_parses_or_raises_one_line_naming_the_file(text):
    try:
        got = parse_route_csv(text, "drawn.csv")
    except MapError as exc:
        assert str(exc).startswith("drawn.csv: ") and "\n" not in str(exc)
    else:
        pts = got.lat_lon if got.lat_lon is not None else got.xy_m
        assert pts.shape[0] >= 2 and np.all(np.isfinite(pts))


@pytest.mark.parametrize("text, problem", [
    ("", "empty CSV"),
    ("a,b\n1,2\n3,4\n", "expected columns lat,lon or x_m,y_m"),
    ("lat,lon\n30,120\n", "at least 2 points"),
    ("lat,lon\n30,120\n31,oops\n", "line 3"),
    ("lat,lon\n30,120\n95,120\n", "latitude outside"),
    ("x_m,y_m\n0,0\nnan,1\n", "NaN"),
])
def test_malformed_csv(text, problem):
    with pytest.raises(MapError, match=problem):
        parse_route_csv(text, "r.csv")


@given(points)
@settings(max_examples=30, deadline=None)
def test_gpx_export_is_valid_gpx_with_the_points(pts):
    root = ET.fromstring(gpx_text(np.array(pts), "a <route> & more"))
    ns = {"g": "http://www.topografix.com/GPX/1/1"}
    got = [(float(p.get("lat")), float(p.get("lon"))) for p in root.findall("g:rte/g:rtept", ns)]
    np.testing.assert_allclose(got, pts, atol=1e-9)
    assert root.find("g:rte/g:name", ns).text == "a <route> & more"


def test_geojson_export_is_lon_lat(tmp_path):
    ll = np.array([[48.1, 11.5], [48.2, 11.6]])
    d = json.loads(write_route_file(tmp_path / "r.geojson", ll).read_text())
    assert d["features"][0]["geometry"]["coordinates"] == [[11.5, 48.1], [11.6, 48.2]]
    with pytest.raises(MapError, match="expected a .gpx or .geojson"):
        write_route_file(tmp_path / "r.kml", ll)


def l_drive(step_m: float = 0.5) -> np.ndarray:
    """100 m east, then 60 m north."""
    a = np.stack([np.arange(0, 100, step_m), np.zeros(int(100 / step_m))], 1)
    b = np.stack([np.full(int(60 / step_m), 100.0), np.arange(0, 60, step_m)], 1)
    return np.concatenate([a, b])


@pytest.mark.parametrize("noise", [0.0, 1.0, 3.0])
def test_hand_drawn_route_stays_near_the_drive_with_the_noise_asked_for(noise):
    drive, dense = l_drive(), l_drive(0.02)
    errs = []
    for seed in range(20):
        pts = route_from_trajectory(drive, noise, np.random.default_rng(seed))
        d = np.min(np.linalg.norm(pts[:, None] - dense[None], axis=2), axis=1)
        errs.append(d)
        gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        assert gaps.max() <= 15.0 + 1.6 * 2 * noise + 1e-6 and len(pts) >= 160 / 15
    rms = np.sqrt(np.mean(np.concatenate(errs) ** 2))
    assert rms == pytest.approx(noise, abs=0.25 * noise + 0.05)


def test_heading_labels_cover_the_straight_runs():
    pts = np.array([[0, 0], [30, 0.5], [60, 0], [100, 0], [100, 20], [100, 40], [100.5, 70]], float)
    labs = straight_runs(pts)
    assert [(h.start, h.end) for h in labs] == [(0, 3), (3, 6)]
    np.testing.assert_allclose(np.degrees([h.heading_rad for h in labs]), [0.0, 90.0], atol=1.0)
