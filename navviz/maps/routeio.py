"""Route files navviz reads as CSV and writes as GPX or GeoJSON (``navviz route --to``).

CSV: a header naming the columns, then one point a row in driving order; either
``lat,lon`` (WGS84 degrees; ``latitude``/``longitude`` and ``lon,lat`` order work too) or
``x_m,y_m`` (the session's local ENU metres). Blank lines and ``#`` comments are skipped.
GPX is written as one ``<rte>`` of ``<rtept>``s (GPX 1.1), GeoJSON as a FeatureCollection
with one LineString in ``[lon, lat]`` order (RFC 7946).
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from navviz.errors import MapError
from navviz.session import atomic_write_bytes

LAT_NAMES, LON_NAMES = ("lat", "latitude"), ("lon", "lng", "long", "longitude")
X_NAMES, Y_NAMES = ("x_m", "x", "east_m"), ("y_m", "y", "north_m")


@dataclass(frozen=True)
class RouteCoords:
    """Route points from a file: ``lat_lon (K, 2)`` degrees or ``xy_m (K, 2)`` local metres (one is None)."""

    lat_lon: np.ndarray | None = None
    xy_m: np.ndarray | None = None


def _columns(header: list[str], path: Path) -> tuple[int, int, bool]:
    """(first, second, is_lat_lon) column indices from a CSV header."""
    names = [h.strip().lower() for h in header]

    def find(options: tuple[str, ...]) -> int | None:
        return next((k for k, n in enumerate(names) if n in options), None)

    lat, lon, x, y = find(LAT_NAMES), find(LON_NAMES), find(X_NAMES), find(Y_NAMES)
    if lat is not None and lon is not None:
        return lat, lon, True
    if x is not None and y is not None:
        return x, y, False
    raise MapError(path, f"CSV header {','.join(header)!r}: expected columns lat,lon or x_m,y_m")


def parse_route_csv(text: str, path: Path | str = "<csv>") -> RouteCoords:
    """The route points of CSV ``text`` (see the module doc); MapError names ``path`` and the line."""
    path = Path(path)
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        rows = [(reader.line_num, r) for r in reader
                if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    except csv.Error as exc:
        raise MapError(path, f"line {reader.line_num}: malformed CSV ({exc})") from None
    if not rows:
        raise MapError(path, "empty CSV: expected a header (lat,lon or x_m,y_m) and points")
    a, b, is_ll = _columns(rows[0][1], path)
    vals = []
    for n, r in rows[1:]:
        try:
            vals.append((float(r[a]), float(r[b])))
        except (IndexError, ValueError):
            raise MapError(path, f"line {n}: expected two numbers in columns {a + 1} and {b + 1}, got {','.join(r)!r}") from None
    pts = np.asarray(vals, np.float64).reshape(-1, 2)
    if not np.all(np.isfinite(pts)):
        raise MapError(path, "NaN or infinite coordinates")
    if len(pts) < 2:
        raise MapError(path, f"a route needs at least 2 points, got {len(pts)}")
    if is_ll:
        if np.any(np.abs(pts[:, 0]) > 90) or np.any(np.abs(pts[:, 1]) > 180):
            raise MapError(path, "latitude outside -90..90 or longitude outside -180..180")
        return RouteCoords(lat_lon=pts)
    return RouteCoords(xy_m=pts)


def read_route_csv(path: Path | str) -> RouteCoords:
    """The route points of a CSV file."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise MapError(path, "no such file") from None
    except (UnicodeDecodeError, IsADirectoryError) as exc:
        raise MapError(path, f"not a text CSV file ({type(exc).__name__})") from None
    return parse_route_csv(text, path)


def gpx_text(lat_lon: np.ndarray, name: str = "navviz route") -> str:
    """A GPX 1.1 document with one route through ``lat_lon (K, 2)``."""
    pts = "\n".join(f'    <rtept lat="{la:.9f}" lon="{lo:.9f}"/>' for la, lo in np.asarray(lat_lon, float))
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            '<gpx version="1.1" creator="navviz" xmlns="http://www.topografix.com/GPX/1/1">\n'
            f"  <rte>\n    <name>{quoteattr(name)[1:-1]}</name>\n{pts}\n  </rte>\n</gpx>\n")


def geojson_text(lat_lon: np.ndarray, name: str = "navviz route") -> str:
    """A GeoJSON FeatureCollection with one LineString through ``lat_lon (K, 2)`` ([lon, lat])."""
    coords = [[round(float(lo), 9), round(float(la), 9)] for la, lo in np.asarray(lat_lon, float)]
    return json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": name}, "geometry": {"type": "LineString", "coordinates": coords}}]})


def write_route_file(path: Path | str, lat_lon: np.ndarray, name: str = "navviz route") -> Path:
    """Write a route as ``.gpx`` or ``.geojson`` / ``.json`` (atomic)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".gpx":
        text = gpx_text(lat_lon, name)
    elif suffix in (".geojson", ".json"):
        text = geojson_text(lat_lon, name)
    else:
        raise MapError(path, "route export: expected a .gpx or .geojson file name")
    atomic_write_bytes(path, text.encode())
    return path


ROUTE_SUFFIXES = (".gpx", ".geojson", ".json", ".csv")


def route_xy_from_file(path: Path, origin_lat_lon: tuple[float, float]) -> np.ndarray:
    """(K, 2) local ENU metres of the route in ``path`` (GPX / GeoJSON / CSV) for a session
    whose world origin is ``origin_lat_lon``."""
    from navviz.maps.geodesy import lat_lon_to_enu

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in ROUTE_SUFFIXES:
        raise MapError(path, f"unknown route file type {suffix!r}; expected {', '.join(ROUTE_SUFFIXES)}")
    if suffix == ".csv":
        coords = read_route_csv(path)
        if coords.xy_m is not None:
            return coords.xy_m
        if coords.lat_lon is None:
            raise MapError(path, "no lat,lon or x_m,y_m columns")
        return lat_lon_to_enu(coords.lat_lon, origin_lat_lon)
    from navviz.maps.routefile import read_route_file

    return lat_lon_to_enu(np.asarray(read_route_file(path).lat_lon, np.float64), origin_lat_lon)
