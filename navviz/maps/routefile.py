"""Route files (GPX, GeoJSON) -> the session's drawn route.

``read_route_file(path).lat_lon -> (N, 2)`` degrees reads the polyline in driving order;
``drawn_route(lat_lon, frame, georef)`` puts it in the session's local metres, discretises it
into vertices every ``spacing_m`` and computes heading labels from its near-straight runs
(GPX and GeoJSON carry no headings), giving the ``DrawnRoute`` stored in ``route/route.json``.

GPX: every ``trk/trkseg/trkpt`` in file order, else every ``rte/rtept``. GeoJSON: a
LineString or MultiLineString, as a bare geometry, a Feature or the line features of a
FeatureCollection in order; coordinates are ``[lon, lat(, alt)]`` (RFC 7946).
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from navviz.errors import NavvizError
from navviz.maps.geodesy import LocalFrame
from navviz.session.layout import DrawnRoute, HeadingLabel
from navviz.session.manifest import Georef


class RouteFileError(NavvizError):
    """A route file that cannot be read; the message names the file and the problem."""

    def __init__(self, path: Path | str, problem: str) -> None:
        super().__init__(f"{path}: {problem}")


def _read_gpx(path: Path) -> list[tuple[float, float]]:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise RouteFileError(path, f"not valid GPX/XML ({exc})") from None
    ns = root.tag[: root.tag.index("}") + 1] if root.tag.startswith("{") else ""
    if root.tag != f"{ns}gpx":
        raise RouteFileError(path, f"not a GPX file (root element {root.tag!r})")
    pts = root.findall(f"{ns}trk/{ns}trkseg/{ns}trkpt") or root.findall(f"{ns}rte/{ns}rtept")
    out = []
    for p in pts:
        try:
            out.append((float(p.attrib["lat"]), float(p.attrib["lon"])))
        except (KeyError, ValueError):
            raise RouteFileError(path, f"a point without a numeric lat/lon: {p.attrib}") from None
    return out


def _lines_of(obj: Any) -> list[list]:
    """The coordinate lists of the line geometries in a GeoJSON object, in order."""
    if not isinstance(obj, dict):
        return []
    kind = obj.get("type")
    if kind == "FeatureCollection":
        return [line for f in obj.get("features", []) for line in _lines_of(f)]
    if kind == "Feature":
        return _lines_of(obj.get("geometry"))
    if kind == "LineString":
        return [obj.get("coordinates", [])]
    if kind == "MultiLineString":
        return list(obj.get("coordinates", []))
    if kind == "GeometryCollection":
        return [line for g in obj.get("geometries", []) for line in _lines_of(g)]
    return []


def _read_geojson(path: Path) -> list[tuple[float, float]]:
    try:
        obj = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RouteFileError(path, f"not valid JSON ({exc})") from None
    out = []
    for line in _lines_of(obj):
        for c in line:
            try:
                out.append((float(c[1]), float(c[0])))
            except (TypeError, ValueError, IndexError):
                raise RouteFileError(path, f"a coordinate that is not [lon, lat]: {c!r}") from None
    return out


READERS: dict[str, Callable[[Path], list[tuple[float, float]]]] = {
    ".gpx": _read_gpx,
    ".geojson": _read_geojson,
    ".json": _read_geojson,
}


@dataclass(frozen=True)
class RouteTrack:
    """A route read from a file: ``lat_lon (N >= 2, 2) float64`` WGS84 degrees in driving order."""

    lat_lon: np.ndarray
    path: Path


def read_route_file(path: Path | str) -> RouteTrack:
    """The route polyline of a GPX or GeoJSON file (readers by suffix in ``READERS``)."""
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise RouteFileError(path, f"unknown route format {path.suffix!r} (expected one of {sorted(READERS)})")
    if not path.is_file():
        raise RouteFileError(path, "no such file")
    ll = np.asarray(reader(path), dtype=np.float64).reshape(-1, 2)
    if len(ll) < 2:
        raise RouteFileError(path, f"a route needs at least 2 points, found {len(ll)}")
    bad = ~np.isfinite(ll).all(1) | (np.abs(ll[:, 0]) > 90) | (np.abs(ll[:, 1]) > 180)
    if bad.any():
        raise RouteFileError(path, f"point {int(np.flatnonzero(bad)[0])} is not a latitude, longitude: {ll[bad][0]}")
    return RouteTrack(ll, path)


def resample_polyline(xy_m: np.ndarray, spacing_m: float) -> np.ndarray:
    """``(N, 2)`` polyline -> ``(K, 2)`` vertices every <= ``spacing_m`` along its arc length (ends kept)."""
    seg = np.linalg.norm(np.diff(xy_m, axis=0), axis=1)
    xy = np.concatenate([xy_m[:1], xy_m[1:][seg > 1e-6]])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    if s[-1] <= 0:
        raise NavvizError("the route has zero length")
    n = max(1, int(np.ceil(s[-1] / spacing_m - 1e-9)))
    t = np.linspace(0.0, s[-1], n + 1)
    return np.stack([np.interp(t, s, xy[:, 0]), np.interp(t, s, xy[:, 1])], 1)


def straight_runs(xy_m: np.ndarray, tol_rad: float = np.radians(6), min_len_m: float = 25.0) -> tuple[HeadingLabel, ...]:
    """Heading labels on runs of vertices ``xy_m (K, 2)`` whose segments stay within ``tol_rad``
    of the run's chord and that are at least ``min_len_m`` long; heading = the chord's direction."""
    d = np.diff(xy_m, axis=0)
    seg_heading = np.arctan2(d[:, 1], d[:, 0])
    out, start = [], 0
    while start < len(d):
        end = start + 1  # the run covers segments start..end-1, vertices start..end
        while end < len(d):
            chord = xy_m[end + 1] - xy_m[start]
            h = np.arctan2(chord[1], chord[0])
            if np.max(np.abs((seg_heading[start:end + 1] - h + np.pi) % (2 * np.pi) - np.pi)) > tol_rad:
                break
            end += 1
        chord = xy_m[end] - xy_m[start]
        if np.hypot(*chord) >= min_len_m:
            out.append(HeadingLabel(start, end, float(np.arctan2(chord[1], chord[0]))))
        start = end
    return tuple(out)


def drawn_route(lat_lon: np.ndarray, frame: LocalFrame, georef: Georef, spacing_m: float = 5.0,
                tol_rad: float = np.radians(6), min_len_m: float = 25.0) -> DrawnRoute:
    """The route ``lat_lon (N, 2)`` as the session's ``DrawnRoute`` in map pixels of ``georef``."""
    xy = resample_polyline(frame.to_enu(lat_lon), spacing_m)
    return DrawnRoute(georef.world_to_px(xy), straight_runs(xy, tol_rad, min_len_m))


def route_from_file(path: Path | str, frame: LocalFrame, georef: Georef, spacing_m: float = 5.0) -> DrawnRoute:
    """``read_route_file`` then ``drawn_route``: a GPX / GeoJSON file as the session's route."""
    try:
        return drawn_route(read_route_file(path).lat_lon, frame, georef, spacing_m)
    except NavvizError as exc:
        if isinstance(exc, RouteFileError):
            raise
        raise RouteFileError(path, str(exc)) from None
