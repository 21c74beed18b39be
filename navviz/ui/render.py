"""Pure drawing for the page: overlays on the camera image, the map view, colour maps.

Functions take arrays and return new ``(H, W, 3) uint8 RGB`` images; nothing here knows
about viser, so each is testable on its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from navviz.evaluate.metrics import centre_line, path_mask
from navviz.geometry import invert_T, project_points, transform_points
from navviz.session import Calibration, LaserScan

PATH_RGB = (40, 220, 80)
REAL_RGB = (40, 120, 255)
CENTRE_RGB = (255, 230, 0)
_TURBO = cv2.applyColorMap(np.arange(256, dtype=np.uint8)[:, None], cv2.COLORMAP_TURBO)[:, 0, ::-1].copy()


@dataclass(frozen=True)
class Toggles:
    """What the camera view overlays besides the predicted path."""

    real_mask: bool = True
    laser: bool = False
    centre_line: bool = True
    laser_colour: str = "height"  # "height" or "intensity" (3D scene)
    relief: bool = False  # 3D scene: the cost map as a height field (else painted on the ground)


def turbo(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """(N,) values to (N, 3) uint8 RGB with OpenCV's turbo colour map over [lo, hi]."""
    v = np.clip((np.asarray(values, np.float32) - np.float32(lo)) * np.float32(255.0 / max(hi - lo, 1e-9)), 0, 255)
    return _TURBO[np.rint(v).astype(np.intp)]


def camera_overlay(image: np.ndarray, path_prob: np.ndarray, calibration: Calibration, toggles: Toggles,
                   real_mask: np.ndarray | None = None, scan: LaserScan | None = None,
                   path: np.ndarray | None = None) -> np.ndarray:
    """The camera image with the predicted path (green tint) and the chosen overlays; the
    centre line is that of ``path`` (``path_mask(path_prob)``, made here when not given)."""
    out = tint(image, path_prob, PATH_RGB)
    if toggles.real_mask and real_mask is not None and real_mask.any():
        contours, _ = cv2.findContours(real_mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(out, contours, -1, REAL_RGB, 2)
    if toggles.laser and scan is not None and len(scan.points_vehicle_m):
        _draw_laser(out, scan, calibration)
    if toggles.centre_line:
        line = centre_line(path_mask(path_prob) if path is None else path)
        if len(line) > 1:
            cv2.polylines(out, [np.round(line).astype(np.int32)], False, CENTRE_RGB, 2)
    return out


def tint(image: np.ndarray, prob: np.ndarray, rgb: tuple[int, int, int], strength: float = 0.55,
         floor: float = 0.02) -> np.ndarray:
    """A new image: ``image`` blended towards ``rgb`` by ``strength * prob`` where ``prob``
    exceeds ``floor``: one pass of OpenCV's per-pixel ``blendLinear`` (~3x faster than
    blending the masked pixels through NumPy fancy indexing)."""
    _, a = cv2.threshold(np.ascontiguousarray(prob, np.float32), floor, 0.0, cv2.THRESH_TOZERO)  # 0 where <= floor
    a = cv2.min(a, 1.0)
    np.multiply(a, np.float32(strength), out=a)
    return cv2.blendLinear(_plane(image.shape, rgb), np.ascontiguousarray(image), a, np.float32(1.0) - a)


_PLANES: dict[tuple, np.ndarray] = {}


def _plane(shape: tuple[int, ...], rgb: tuple[int, int, int]) -> np.ndarray:
    """A read-only image of one colour (kept: filling it costs as much as the blend)."""
    key = (tuple(shape), tuple(int(v) for v in rgb))
    plane = _PLANES.get(key)
    if plane is None:
        if len(_PLANES) > 16:
            _PLANES.clear()
        plane = np.empty(shape, np.uint8)
        plane[:] = rgb
        plane.flags.writeable = False
        _PLANES[key] = plane
    return plane


def _draw_laser(out: np.ndarray, scan: LaserScan, calibration: Calibration) -> None:
    """Laser points projected into the image, coloured by depth (in place)."""
    pc = transform_points(invert_T(calibration.T_vehicle_camera), scan.points_vehicle_m.astype(np.float64))
    uv, front = project_points(calibration.K, pc)
    h, w = out.shape[:2]
    # the pixel a point falls in is its rounded coordinate: decide inside/outside on that
    # integer (a point at u = 647.6 rounds to column 648 of a 648-wide image: outside)
    ok = front & np.isfinite(uv).all(axis=1)
    px = np.floor(uv[ok] + 0.5).astype(np.int64)
    inside = (px[:, 0] >= 0) & (px[:, 0] < w) & (px[:, 1] >= 0) & (px[:, 1] < h)
    px, depth = px[inside], pc[ok, 2][inside]
    out[px[:, 1], px[:, 0]] = turbo(depth, 0.0, 40.0)


def label(image: np.ndarray, text: str) -> np.ndarray:
    """A copy of ``image`` with ``text`` in its top-left corner."""
    out = image.copy()
    cv2.rectangle(out, (0, 0), (8 + 9 * len(text), 20), (0, 0, 0), -1)
    cv2.putText(out, text, (4, 15), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return out


def side_by_side(images: list[np.ndarray], gap_px: int = 4) -> np.ndarray:
    """Images of equal height next to each other with a white gap."""
    h = max(i.shape[0] for i in images)
    parts = []
    for k, img in enumerate(images):
        if img.shape[0] != h:
            img = cv2.resize(img, (round(img.shape[1] * h / img.shape[0]), h), interpolation=cv2.INTER_NEAREST)
        parts.append(img)
        if k < len(images) - 1:
            parts.append(np.full((h, gap_px, 3), 255, np.uint8))
    return np.concatenate(parts, axis=1)


def stacked(images: list[np.ndarray], gap_px: int = 4) -> np.ndarray:
    """Images of equal width above each other with a white gap."""
    w = max(i.shape[1] for i in images)
    parts = []
    for k, img in enumerate(images):
        if img.shape[1] != w:
            img = cv2.resize(img, (w, round(img.shape[0] * w / img.shape[1])), interpolation=cv2.INTER_AREA)
        parts.append(img)
        if k < len(images) - 1:
            parts.append(np.full((gap_px, w, 3), 255, np.uint8))
    return np.concatenate(parts, axis=0)


def height_colours(points_vehicle_m: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 colours of laser points by height above the ground (-0.5..3 m)."""
    return turbo(points_vehicle_m[:, 2], -0.5, 3.0)


def intensity_colours(intensity: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 colours of laser points by return intensity."""
    return turbo(intensity.astype(np.float64), 0.0, 255.0)


def inset(image: np.ndarray, small: np.ndarray, height_frac: float = 0.45, margin_px: int = 4) -> np.ndarray:
    """A copy of ``image`` with ``small`` scaled to ``height_frac`` of its height in the top-right corner."""
    out = image.copy()
    h = max(8, int(image.shape[0] * height_frac))
    w = max(8, round(small.shape[1] * h / small.shape[0]))
    tile = cv2.resize(small, (w, h), interpolation=cv2.INTER_AREA)
    y0, x0 = margin_px, image.shape[1] - w - margin_px
    out[y0 - 1:y0 + h + 1, x0 - 1:x0 + w + 1] = 255
    out[y0:y0 + h, x0:x0 + w] = tile
    return out


def upscale(image: np.ndarray, min_side_px: int) -> np.ndarray:
    """Nearest-neighbour upscale by an integer factor so the shorter side is >= ``min_side_px``."""
    k = max(1, -(-min_side_px // min(image.shape[:2])))
    return image if k == 1 else cv2.resize(image, None, fx=k, fy=k, interpolation=cv2.INTER_NEAREST)


def scale_and_north(image: np.ndarray, metres_per_px: float, north_ccw_from_up_rad: float,
                    bar_m: float = 5.0) -> np.ndarray:
    """A copy of a heading-up picture with a ``bar_m`` scale bar (bottom left) and a north
    arrow (top right) turned ``north_ccw_from_up_rad`` counter-clockwise from the picture's up."""
    out = image.copy()
    h, w = out.shape[:2]
    m = max(6, h // 40)
    bar_px = int(round(bar_m / metres_per_px))
    y = h - m - 2
    cv2.rectangle(out, (m - 2, y - 16), (m + bar_px + 2, y + 5), (255, 255, 255), -1)
    cv2.line(out, (m, y), (m + bar_px, y), (0, 0, 0), 3)
    for x in (m, m + bar_px):
        cv2.line(out, (x, y - 5), (x, y + 3), (0, 0, 0), 2)
    cv2.putText(out, f"{bar_m:g} m", (m + 2, y - 5), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    r = max(10, h // 14)
    c = np.array([w - m - r, m + r], np.float64)
    d = np.array([-np.sin(north_ccw_from_up_rad), -np.cos(north_ccw_from_up_rad)])
    cv2.circle(out, (int(c[0]), int(c[1])), r + 3, (255, 255, 255), -1, cv2.LINE_AA)
    tip, tail = c + d * r, c - d * r * 0.6
    cv2.arrowedLine(out, (int(tail[0]), int(tail[1])), (int(tip[0]), int(tip[1])), (0, 0, 0), 2, cv2.LINE_AA,
                    tipLength=0.45)
    n = c - d * r * 0.75 + np.array([-4.0, 4.0])  # "N" at the arrow's tail side, inside the disc
    cv2.putText(out, "N", (int(n[0]), int(n[1])), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (200, 0, 0), 1, cv2.LINE_AA)
    return out
