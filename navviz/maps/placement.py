"""Placing a plan-view map image in a session's local frame.

``place_world_file(png, pgw, crs, frame)`` reads an ESRI world file (six lines A, D, B, E, C, F:
``x = A*col + B*row + C``, ``y = D*col + E*row + F`` at pixel *centres*, in the map's CRS) and
fits the session's affine ``world_from_map_px`` (pixel *corners*, local ENU metres) through
pyproj; a map too large for one affine in the local frame is refused with the fit error.
``blank_map(xy_m)`` is the plain map of a drive that has none yet.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from navviz.errors import NavvizError
from navviz.maps.geodesy import GeodesyError, LocalFrame
from navviz.session.manifest import Georef, ManifestError

LAND_RGB = (242, 239, 233)
MAX_AFFINE_ERROR_M = 0.05  # a map whose projection into the local frame bends more than this is refused


class MapPlacementError(NavvizError):
    """A map image or world file that cannot be placed; names the file."""

    def __init__(self, path: Path | str, problem: str) -> None:
        super().__init__(f"{path}: {problem}")


def read_world_file(path: Path | str) -> np.ndarray:
    """(2, 3) ``[x, y] = W @ [col, row, 1]`` at pixel centres, in the map's CRS units."""
    path = Path(path)
    try:
        vals = [float(v) for v in path.read_text().split()]
    except FileNotFoundError:
        raise MapPlacementError(path, "no such world file") from None
    except (ValueError, UnicodeDecodeError):
        raise MapPlacementError(path, "a world file holds six numbers, one a line (A D B E C F)") from None
    if len(vals) != 6 or not np.all(np.isfinite(vals)):
        raise MapPlacementError(path, f"a world file holds six numbers (A D B E C F), found {len(vals)}")
    a, d, b, e, c, f = vals
    W = np.array([[a, b, c], [d, e, f]])
    if abs(a * e - b * d) < 1e-18:
        raise MapPlacementError(path, "singular world file (zero pixel size)")
    return W


def read_map_image(path: Path | str) -> np.ndarray:
    """(H, W, 3) uint8 RGB of a PNG/JPEG map image."""
    path = Path(path)
    if not path.is_file():
        raise MapPlacementError(path, "no such map image")
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise MapPlacementError(path, "not an image cv2 can read")
    return np.ascontiguousarray(img[:, :, ::-1])


def place_world_file(image_path: Path | str, world_path: Path | str, crs: str,
                     frame: LocalFrame) -> tuple[np.ndarray, Georef]:
    """The map image and its georeference in ``frame`` (an affine fitted on a 9x9 pixel grid)."""
    rgb = read_map_image(image_path)
    W = read_world_file(world_path)
    h, w = rgb.shape[:2]
    uu, vv = np.meshgrid(np.linspace(0, w, 9), np.linspace(0, h, 9))
    uv = np.stack([uu.ravel(), vv.ravel()], 1)  # pixel corners (navviz) ...
    crs_xy = np.c_[uv - 0.5, np.ones(len(uv))] @ W.T  # ... are centres minus half a pixel in the world file
    try:
        xy = frame.from_crs(crs)(crs_xy)
    except GeodesyError as exc:
        raise MapPlacementError(world_path, str(exc)) from None
    A, *_ = np.linalg.lstsq(np.c_[uv, np.ones(len(uv))], xy, rcond=None)
    err = np.abs(np.c_[uv, np.ones(len(uv))] @ A - xy).max()
    if err > MAX_AFFINE_ERROR_M:
        raise MapPlacementError(world_path, f"the map bends {err:.2f} m from an affine in the local frame "
                                f"(limit {MAX_AFFINE_ERROR_M} m): crop it or give a CRS closer to the drive")
    try:
        return rgb, Georef(A.T, frame.origin_lat_lon)
    except ManifestError as exc:
        raise MapPlacementError(world_path, str(exc)) from None


def blank_map(xy_m: np.ndarray, frame: LocalFrame, res_m: float = 0.5, margin_m: float = 60.0,
              max_px: int = 8000) -> tuple[np.ndarray, Georef]:
    """A plain land-coloured map covering ``xy_m (N, 2)`` plus a margin, north up."""
    lo = np.floor(np.min(xy_m, 0) - margin_m)
    hi = np.ceil(np.max(xy_m, 0) + margin_m)
    res = max(res_m, float(np.max(hi - lo)) / max_px)
    w, h = (int(np.ceil(v)) for v in (hi - lo) / res)
    rgb = np.empty((h, w, 3), np.uint8)
    rgb[:] = LAND_RGB
    A = np.array([[res, 0.0, lo[0]], [0.0, -res, lo[1] + h * res]])
    return rgb, Georef(A, frame.origin_lat_lon)
