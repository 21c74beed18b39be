"""OSM fixtures written with pyosmium's writer, and a projection for them.

The fixture town (metres east / north of the origin): an east-west primary road (width
tag 12 m) through (0, 0)..(200, 0), a north road (lanes=1) from (100, 0) to (100, 120) that
ends on it (a T-junction at (100, 0)), a residential road from (100, 120) to (200, 120)
meeting the north road end to end (a bend, not a junction), a footway, a building, a lake,
a park and a car park.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from navviz.maps.osm import NewWay, write_osm

ORIGIN = (48.137, 11.575)
R = 6_378_137.0


def to_lat_lon(xy_m: np.ndarray) -> np.ndarray:
    """Test projection (local tangent plane): metres -> degrees."""
    xy = np.asarray(xy_m, np.float64).reshape(-1, 2)
    lat = ORIGIN[0] + np.degrees(xy[:, 1] / R)
    lon = ORIGIN[1] + np.degrees(xy[:, 0] / (R * np.cos(np.radians(ORIGIN[0]))))
    return np.stack([lat, lon], 1)


def to_xy(lat_lon: np.ndarray) -> np.ndarray:
    """The inverse of ``to_lat_lon``."""
    ll = np.asarray(lat_lon, np.float64).reshape(-1, 2)
    y = np.radians(ll[:, 0] - ORIGIN[0]) * R
    x = np.radians(ll[:, 1] - ORIGIN[1]) * R * np.cos(np.radians(ORIGIN[0]))
    return np.stack([x, y], 1)


# way name -> (points in metres, tags); node ids are shared where points coincide
TOWN: dict[str, tuple[list[tuple[float, float]], dict[str, str]]] = {
    "main": ([(0, 0), (50, 0), (100, 0), (150, 0), (200, 0)], {"highway": "primary", "width": "12"}),
    "north": ([(100, 0), (100, 60), (100, 120)], {"highway": "tertiary", "lanes": "1"}),
    "east": ([(100, 120), (200, 120)], {"highway": "residential"}),
    "walk": ([(20, 40), (60, 40), (60, 100)], {"highway": "footway"}),
    "house": ([(130, 30), (170, 30), (170, 60), (130, 60), (130, 30)], {"building": "yes"}),
    "lake": ([(20, -80), (80, -80), (80, -40), (20, -40), (20, -80)], {"natural": "water"}),
    "park": ([(130, -80), (190, -80), (190, -40), (130, -40), (130, -80)], {"leisure": "park"}),
    "lot": ([(20, 60), (50, 60), (50, 90), (20, 90), (20, 60)], {"amenity": "parking"}),
}


def write_town(path: Path, ways: dict | None = None) -> Path:
    """Write the fixture town (or ``ways`` in the same form) as an OSM file."""
    ids: dict[tuple[float, float], int] = {}
    out = []
    for pts, tags in (ways or TOWN).values():
        out.append(NewWay([ids.setdefault(p, len(ids) + 1) for p in pts], tags))
    ll = to_lat_lon(np.array(list(ids), np.float64))
    return write_osm(path, {i: tuple(ll[k]) for k, i in enumerate(ids.values())}, out)
