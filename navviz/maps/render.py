"""OpenStreetMap ways drawn as a plan-view map in the style of a public web map (cv2).

Roads are light on a darker ground, each with a grey casing, as wide as their
``width`` tag, else ``lanes`` x 3.25 m, else a width by ``highway`` class; footways, buildings,
water, green and parking are drawn under them. The map is north-up in a local projected
frame: ``project(lat_lon (n, 2)) -> xy_m (n, 2)`` metres east / north (the session's ENU
frame), at ``px_per_m`` pixels a metre, and comes with its affine georeference.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np

from navviz.maps.osm import OsmData, OsmWay

Project = Callable[[np.ndarray], np.ndarray]
Style = Literal["web", "plain"]
STYLES: tuple[str, ...] = ("web", "plain")
LANE_M = 3.25

# default carriageway width by highway class, metres (used without width / lanes tags)
ROAD_WIDTH_M: dict[str, float] = {
    "motorway": 14.0, "trunk": 12.0, "primary": 11.0, "secondary": 10.0, "tertiary": 9.0,
    "unclassified": 7.0, "residential": 7.0, "living_street": 6.0, "road": 7.0, "service": 4.5,
}
FOOTWAY_WIDTH_M: dict[str, float] = {
    "footway": 2.0, "path": 1.5, "pedestrian": 4.0, "cycleway": 2.0, "steps": 2.0, "track": 3.0, "bridleway": 2.0,
}
GREEN_TAGS = {("leisure", "park"), ("leisure", "garden"), ("leisure", "pitch"), ("landuse", "grass"),
              ("landuse", "forest"), ("landuse", "meadow"), ("landuse", "recreation_ground"),
              ("landuse", "village_green"), ("natural", "wood"), ("natural", "scrub"), ("natural", "grassland")}
WATER_AREA_TAGS = {("natural", "water"), ("waterway", "riverbank"), ("landuse", "reservoir"), ("landuse", "basin")}
WATER_LINE_M: dict[str, float] = {"river": 12.0, "canal": 8.0, "stream": 3.0, "ditch": 1.5, "drain": 1.5}


@dataclass(frozen=True)
class Palette:
    """RGB colours of one style."""

    ground: tuple[int, int, int]
    green: tuple[int, int, int]
    water: tuple[int, int, int]
    parking: tuple[int, int, int]
    building: tuple[int, int, int]
    building_edge: tuple[int, int, int]
    footway: tuple[int, int, int]
    road: tuple[int, int, int]
    casing: tuple[int, int, int]


PALETTES: dict[str, Palette] = {
    "web": Palette(ground=(224, 220, 212), green=(200, 228, 186), water=(166, 206, 227), parking=(238, 238, 238),
                   building=(214, 204, 196), building_edge=(186, 172, 161), footway=(236, 150, 128),
                   road=(255, 255, 255), casing=(168, 165, 160)),
    "plain": Palette(ground=(255, 255, 255), green=(255, 255, 255), water=(255, 255, 255), parking=(255, 255, 255),
                     building=(230, 230, 230), building_edge=(230, 230, 230), footway=(255, 255, 255),
                     road=(120, 120, 120), casing=(120, 120, 120)),
}


def parse_width_m(text: str | None) -> float | None:
    """Metres from a ``width`` tag ("7", "7.5 m", "7,5"); None when absent or not a length."""
    if text is None:
        return None
    m = re.fullmatch(r"\s*(\d+(?:[.,]\d+)?)\s*(m|meters|metres)?\s*", text)
    if m is None:
        return None
    v = float(m.group(1).replace(",", "."))
    return v if 0.5 <= v <= 60.0 else None


def road_width_m(tags: Mapping[str, str]) -> float | None:
    """Carriageway width of a road way, metres, or None when it is not a road for cars."""
    hw = tags.get("highway", "")
    base = hw.removesuffix("_link")
    if base not in ROAD_WIDTH_M:
        return None
    w = parse_width_m(tags.get("width"))
    if w is not None:
        return w
    lanes = tags.get("lanes", "")
    if lanes.isdigit() and 1 <= int(lanes) <= 12:
        return int(lanes) * LANE_M
    return ROAD_WIDTH_M[base] * (0.7 if hw.endswith("_link") else 1.0)


def footway_width_m(tags: Mapping[str, str]) -> float | None:
    """Width of a footway / path / cycleway, metres, or None for other ways."""
    hw = tags.get("highway", "")
    if hw not in FOOTWAY_WIDTH_M:
        return None
    return parse_width_m(tags.get("width")) or FOOTWAY_WIDTH_M[hw]


def _is(tags: Mapping[str, str], pairs: set[tuple[str, str]]) -> bool:
    return any(tags.get(k) == v for k, v in pairs)


@dataclass(frozen=True)
class MapCanvas:
    """Where the map lies: world ``x0_y0`` (south-west corner, metres), size in pixels,
    ``px_per_m``. Pixel (u, v) covers world x in x0 + [u, u+1] / px_per_m, y from the top."""

    x0_m: float
    y0_m: float
    width_px: int
    height_px: int
    px_per_m: float

    @classmethod
    def around(cls, xy_min_m: np.ndarray, xy_max_m: np.ndarray, px_per_m: float) -> MapCanvas:
        """The canvas covering the box ``xy_min_m .. xy_max_m``."""
        size = np.ceil((np.asarray(xy_max_m) - np.asarray(xy_min_m)) * px_per_m).astype(int)
        return cls(float(xy_min_m[0]), float(xy_min_m[1]), int(max(size[0], 1)), int(max(size[1], 1)), px_per_m)

    @property
    def world_from_map_px(self) -> np.ndarray:
        """(2, 3) affine: world metres from map pixels (pixel corners), as ``Georef`` stores it."""
        r = 1.0 / self.px_per_m
        return np.array([[r, 0.0, self.x0_m], [0.0, -r, self.y0_m + self.height_px * r]])

    def to_cv(self, xy_m: np.ndarray) -> np.ndarray:
        """(n, 2) int32 cv2 fixed-point (shift 4) points; cv2 puts integers at pixel centres."""
        u = (xy_m[:, 0] - self.x0_m) * self.px_per_m - 0.5
        v = self.height_px - (xy_m[:, 1] - self.y0_m) * self.px_per_m - 0.5
        return np.round(np.stack([u, v], 1) * 16).astype(np.int32)


SHIFT = 4


def _line(img: np.ndarray, pts: np.ndarray, colour: tuple[int, int, int], width_px: float) -> None:
    cv2.polylines(img, [pts], False, colour, max(1, int(round(width_px))), cv2.LINE_8, SHIFT)


def _area(img: np.ndarray, pts: np.ndarray, colour: tuple[int, int, int], edge: tuple[int, int, int] | None = None) -> None:
    cv2.fillPoly(img, [pts], colour, cv2.LINE_8, SHIFT)
    if edge is not None:
        cv2.polylines(img, [pts], True, edge, 1, cv2.LINE_8, SHIFT)


def render_map(osm: OsmData, project: Project, canvas: MapCanvas, style: Style = "web") -> np.ndarray:
    """(H, W, 3) uint8 RGB plan-view map of ``osm`` on ``canvas`` (see the module doc)."""
    pal = PALETTES[style]
    img = np.empty((canvas.height_px, canvas.width_px, 3), np.uint8)
    img[:] = pal.ground
    k = canvas.px_per_m
    xy = {w.way_id: canvas.to_cv(project(w.lat_lon)) for w in osm.ways}
    layers: list[tuple[OsmWay, np.ndarray]] = [(w, xy[w.way_id]) for w in osm.ways]
    for w, p in layers:
        if w.closed and _is(w.tags, GREEN_TAGS):
            _area(img, p, pal.green)
    for w, p in layers:
        if w.closed and _is(w.tags, WATER_AREA_TAGS):
            _area(img, p, pal.water)
        elif w.tags.get("waterway") in WATER_LINE_M:
            _line(img, p, pal.water, WATER_LINE_M[w.tags["waterway"]] * k)
    for w, p in layers:
        if w.closed and w.tags.get("amenity") == "parking":
            _area(img, p, pal.parking, pal.casing)
    for w, p in layers:
        if w.closed and "building" in w.tags and w.tags["building"] != "no":
            _area(img, p, pal.building, pal.building_edge)
    for w, p in layers:
        fw = footway_width_m(w.tags)
        if fw is not None:
            _line(img, p, pal.footway, fw * k)
    roads = [(rw, p) for rw, p in [(road_width_m(w.tags), p) for w, p in layers] if rw is not None]
    casing_px = max(1.0, 0.6 * k)  # the outline: about 0.6 m (at least a pixel) each side
    for rw, p in roads:
        _line(img, p, pal.casing, rw * k + 2 * casing_px)
    for rw, p in roads:
        _line(img, p, pal.road, rw * k)
    return img
