"""The plan-view map: the route, the precise trajectory, the GPS track and the DTW links.

``MapCanvas`` draws the static layers once on a copy of the session map (one image, the
size of the map) and then cuts per-frame views out of it: a north-up crop for the map
panel, and a vehicle-aligned ground texture for the 3D scene (which is clickable).
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from navviz.session import Georef

ROUTE_RGB = (220, 40, 40)
TRAJ_RGB = (30, 60, 200)
GPS_RGB = (255, 140, 0)
LINK_RGB = (120, 120, 120)
PIN_RGB = (0, 170, 0)
BREAK_RGB = (200, 0, 200)


def _affine_world_to_px(georef: Georef, xy_m: np.ndarray) -> np.ndarray:
    return georef.world_to_px(np.asarray(xy_m, np.float64).reshape(-1, 2))


class MapCanvas:
    """Static map layers drawn once; ``view`` and ``ground_texture`` crop it per frame."""

    def __init__(self, map_rgb: np.ndarray, georef: Georef, route_xy_m: np.ndarray, traj_xy_m: np.ndarray,
                 gps_xy_m: np.ndarray) -> None:
        self.georef = georef
        self.mpp = georef.metres_per_px
        base = map_rgb.copy()
        step = max(1, len(traj_xy_m) // 20000)
        gps_px = np.round(_affine_world_to_px(georef, gps_xy_m[::step])).astype(np.int32)
        for u, v in gps_px:
            cv2.circle(base, (int(u), int(v)), 1, GPS_RGB, -1)
        cv2.polylines(base, [np.round(_affine_world_to_px(georef, traj_xy_m[::step])).astype(np.int32)], False,
                      TRAJ_RGB, 1, cv2.LINE_AA)
        route_px = _affine_world_to_px(georef, route_xy_m)
        cv2.polylines(base, [np.round(route_px).astype(np.int32)], False, ROUTE_RGB, 1, cv2.LINE_AA)
        for u, v in np.round(route_px[:: max(1, int(round(3.0 / max(self._route_spacing(route_xy_m), 1e-3))))]):
            cv2.circle(base, (int(u), int(v)), 1, ROUTE_RGB, -1)
        self.base = base

    @staticmethod
    def _route_spacing(route_xy_m: np.ndarray) -> float:
        return float(np.median(np.linalg.norm(np.diff(route_xy_m, axis=0), axis=1))) if len(route_xy_m) > 1 else 1.0

    def view(self, center_xy_m: np.ndarray, window_m: float, out_px: int, links: list[tuple[np.ndarray, np.ndarray]],
             pins: Sequence[tuple[np.ndarray, np.ndarray, str]], current: tuple[np.ndarray, float], gps_xy_m: np.ndarray,
             aligned_xy_m: np.ndarray) -> np.ndarray:
        """North-up crop of ``window_m`` around ``center_xy_m`` resized to ``out_px``, with the
        DTW links (frame xy, route xy), pins (frame xy, route xy, kind), the current pose
        (xy, yaw), its GPS position and its aligned route point."""
        c = _affine_world_to_px(self.georef, center_xy_m)[0]
        half = window_m / 2 / self.mpp
        scale = out_px / (2 * half)
        # output = (px - (c - half)) * scale
        A = np.array([[scale, 0, -(c[0] - half) * scale], [0, scale, -(c[1] - half) * scale]])
        out = cv2.warpAffine(self.base, A, (out_px, out_px), flags=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR,
                             borderMode=cv2.BORDER_CONSTANT, borderValue=(245, 245, 245))

        def to_out(xy: np.ndarray) -> np.ndarray:
            return np.round(_affine_world_to_px(self.georef, xy) @ A[:, :2].T + A[:, 2]).astype(np.int32)

        if links:  # one transform and one polylines call for all links
            ends = to_out(np.asarray([[a, b] for a, b in links], np.float64).reshape(-1, 2)).reshape(-1, 2, 2)
            cv2.polylines(out, list(ends), False, LINK_RGB, 1, cv2.LINE_AA)
        for a, b, kind in pins:
            pa, pb = to_out(a)[0], to_out(b)[0]
            col = PIN_RGB if kind == "pin" else BREAK_RGB
            cv2.line(out, tuple(int(v) for v in pa), tuple(int(v) for v in pb), col, 2, cv2.LINE_AA)
            cv2.circle(out, tuple(int(v) for v in pb), 4, col, -1)
        xy, yaw = current
        p = to_out(xy)[0]
        tip = to_out(np.asarray(xy) + 6.0 * np.array([np.cos(yaw), np.sin(yaw)]))[0]
        cv2.circle(out, tuple(int(v) for v in to_out(gps_xy_m)[0]), 5, GPS_RGB, 2)
        cv2.circle(out, tuple(int(v) for v in to_out(aligned_xy_m)[0]), 5, (255, 0, 255), 2)
        cv2.arrowedLine(out, tuple(int(v) for v in p), tuple(int(v) for v in tip), (0, 0, 0), 2, tipLength=0.35)
        cv2.circle(out, tuple(int(v) for v in p), 5, (255, 220, 0), -1)
        cv2.circle(out, tuple(int(v) for v in p), 5, (0, 0, 0), 1)
        return out

    def ground_texture(self, pose_xyyaw: np.ndarray, extent_m: float, size_px: int) -> np.ndarray:
        """The map around the vehicle in the vehicle frame, as viser lays an image on its
        plane (``add_image``: a three.js plane turned by pi about x, so column -> +x and row
        down -> +y): column -> +x (forward), row down -> +y (left). The texture of a plane of
        ``extent_m`` centred on the vehicle."""
        x, y, yaw = (float(v) for v in pose_xyyaw)
        mpp = extent_m / size_px
        h = size_px / 2
        c, s = np.cos(yaw), np.sin(yaw)

        def world(a: float, b: float) -> np.ndarray:
            vx, vy = (a - h) * mpp, (b - h) * mpp
            return np.array([x + c * vx - s * vy, y + s * vx + c * vy])

        px = _affine_world_to_px(self.georef, np.stack([world(0, 0), world(1, 0), world(0, 1)]))
        A = np.stack([px[1] - px[0], px[2] - px[0], px[0]], 1)
        return cv2.warpAffine(self.base, A, (size_px, size_px), flags=cv2.WARP_INVERSE_MAP | cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=(245, 245, 245))
