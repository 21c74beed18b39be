"""Route files: GPX and GeoJSON polylines become the drawn route, with heading labels on straight runs."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from navviz.maps.geodesy import LocalFrame
from navviz.maps.routefile import RouteFileError, drawn_route, read_route_file, route_from_file
from navviz.session import Georef

FRAME = LocalFrame.from_origin(49.0111, 8.4167)
GEOREF = Georef(np.array([[0.5, 0.0, -100.0], [0.0, -0.5, 300.0]]), FRAME.origin_lat_lon)
# an L: 200 m east, then a quarter circle of radius 20 m, then 150 m north
_ARC = np.radians(np.linspace(-90, 0, 10))[1:-1]
L_XY = np.concatenate([[[0.0, 0.0], [200.0, 0.0]], np.stack([200 + 20 * np.cos(_ARC), 20 + 20 * np.sin(_ARC)], 1),
                       [[220.0, 20.0], [220.0, 170.0]]])


def write_gpx(path, lat_lon, kind="trk"):
    ns = "http://www.topografix.com/GPX/1/1"
    root = ET.Element(f"{{{ns}}}gpx", version="1.1", creator="test")
    parent = ET.SubElement(ET.SubElement(root, f"{{{ns}}}trk"), f"{{{ns}}}trkseg") if kind == "trk" else \
        ET.SubElement(root, f"{{{ns}}}rte")
    for lat, lon in lat_lon:
        ET.SubElement(parent, f"{{{ns}}}{kind}pt", lat=f"{lat:.9f}", lon=f"{lon:.9f}")
    ET.ElementTree(root).write(path, xml_declaration=True, encoding="utf-8")


@pytest.mark.parametrize("fmt", ["gpx-trk", "gpx-rte", "geojson"])
def test_route_file_round_trip(tmp_path, fmt):
    ll = FRAME.to_lat_lon(L_XY)
    if fmt.startswith("gpx"):
        path = tmp_path / "r.gpx"
        write_gpx(path, ll, fmt[4:])
    else:
        path = tmp_path / "r.geojson"
        feat = {"type": "Feature", "properties": {}, "geometry": {"type": "LineString",
                                                                   "coordinates": ll[:, ::-1].tolist()}}
        path.write_text(json.dumps({"type": "FeatureCollection", "features": [feat]}))
    got = read_route_file(path).lat_lon
    assert np.abs(FRAME.to_enu(got) - L_XY).max() < 1e-3  # 9 decimals of a degree are 0.1 mm
    route = route_from_file(path, FRAME, GEOREF, spacing_m=5.0)
    xy = GEOREF.px_to_world(route.points_px)
    step = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    assert step.max() <= 5.0 + 1e-9 and step.min() > 4.0
    headings = sorted(np.degrees(h.heading_rad) for h in route.heading_labels)
    assert len(headings) == 2 and abs(headings[0]) < 0.5 and abs(headings[1] - 90) < 0.5
    for lab in route.heading_labels:  # each label covers its straight leg, not the bend
        run = xy[lab.start:lab.end + 1]
        assert np.hypot(*(run[-1] - run[0])) > 140


def test_a_wiggly_line_gets_no_label():
    t = np.linspace(0, 200, 80)
    xy = np.stack([t, 8 * np.sin(t / 6)], 1)
    assert drawn_route(FRAME.to_lat_lon(xy), FRAME, GEOREF).heading_labels == ()


@pytest.mark.parametrize("name,text,match", [
    ("a.gpx", "<gpx><trk><trkseg><trkpt lat='1' lon='2'/></trkseg></trk></gpx>", "at least 2 points"),
    ("b.gpx", "<gpx><trk>", "not valid GPX"),
    ("c.gpx", "<kml/>", "not a GPX file"),
    ("d.geojson", '{"type": "LineString", "coordinates": [[8, 49], [8, 95]]}', "not a latitude"),
    ("e.geojson", "{nope", "not valid JSON"),
    ("f.kml", "<kml/>", "unknown route format"),
])
def test_bad_route_files_are_named(tmp_path, name, text, match):
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(RouteFileError, match=match) as e:
        read_route_file(p)
    assert name in str(e.value)
