"""``navviz preview``: one frame as a picture a person can check at a glance.

Left: the camera image with the laser points projected into it, coloured by range.
Right: the map around the vehicle with the drawn route (blue), the driven trajectory
(red), the GPS fixes (orange) and the vehicle (black arrow).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from navviz.errors import NavvizError
from navviz.geometry import invert_T, project_points, transform_points
from navviz.session import Session


def laser_overlay(image: np.ndarray, points_vehicle_m: np.ndarray, calibration, max_range_m: float = 40.0) -> np.ndarray:
    """Copy of ``image (H, W, 3) uint8 RGB`` with laser points drawn, colour = range (turbo)."""
    T = invert_T(calibration.T_vehicle_camera)
    pc = transform_points(T, points_vehicle_m.astype(np.float64))
    uv, front = project_points(calibration.K, pc)
    h, w = image.shape[:2]
    ok = front & (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
    rng = np.linalg.norm(pc[ok], axis=1)
    lut = cv2.applyColorMap(np.arange(256, dtype=np.uint8)[:, None], cv2.COLORMAP_TURBO)[:, 0, ::-1]
    col = lut[np.clip(rng / max_range_m * 255, 0, 255).astype(np.uint8)]
    out = image.copy()
    for (u, v), c in zip(uv[ok].astype(int), col):
        cv2.circle(out, (int(u), int(v)), 1, tuple(int(x) for x in c), -1)
    return out


def map_panel(s: Session, frame: int, size_px: int, half_extent_m: float = 60.0) -> np.ndarray:
    """(size, size, 3) map crop centred on the vehicle, north up, with route, trajectory, GPS."""
    g = s.manifest.georef
    pose = s.pose_at_frames(np.array([frame]))[0]
    scale = size_px / (2 * half_extent_m)  # panel px per metre

    def to_panel(xy: np.ndarray) -> np.ndarray:
        d = np.asarray(xy, np.float64) - pose[:2]
        return np.stack([size_px / 2 + d[:, 0] * scale, size_px / 2 - d[:, 1] * scale], 1)

    corners = np.array([[-1, 1], [1, 1], [1, -1]]) * half_extent_m + pose[:2]
    src = g.world_to_px(corners).astype(np.float32)
    dst = np.array([[0, 0], [size_px, 0], [size_px, size_px]], np.float32)
    panel = cv2.warpAffine(s.map_image, cv2.getAffineTransform(src, dst), (size_px, size_px), flags=cv2.INTER_LINEAR,
                           borderValue=(255, 255, 255))
    route = to_panel(g.px_to_world(s.route.points_px))
    cv2.polylines(panel, [np.round(route).astype(np.int32)], False, (40, 90, 220), 2, cv2.LINE_AA)
    for p in np.round(route).astype(int):
        cv2.circle(panel, tuple(p), 2, (40, 90, 220), -1)
    traj = to_panel(s.pose_at_frames(np.arange(frame + 1))[:, :2])
    cv2.polylines(panel, [np.round(traj).astype(np.int32)], False, (220, 40, 40), 2, cv2.LINE_AA)
    seen = s.gps_stamp_s <= s.frame_stamp_s[frame]
    for p in np.round(to_panel(np.asarray(s.gps_enu_m)[seen])).astype(int):
        cv2.circle(panel, tuple(p), 2, (240, 150, 20), -1)
    c = np.array([size_px / 2, size_px / 2])
    tip = c + 14 * np.array([np.cos(pose[3]), -np.sin(pose[3])])
    cv2.arrowedLine(panel, tuple(c.astype(int)), tuple(tip.astype(int)), (0, 0, 0), 2, tipLength=0.4)
    return panel


def preview_image(session: Session, frame: int) -> np.ndarray:
    """(H, W + H, 3) uint8 RGB: camera + laser beside the map panel."""
    if not 0 <= frame < session.num_frames:
        raise NavvizError(f"{session.folder}: frame {frame} outside 0..{session.num_frames - 1}")
    cam = laser_overlay(session.image(frame), session.laser(frame).points_vehicle_m, session.manifest.calibration)
    h = cam.shape[0]
    panel = map_panel(session, frame, h)
    out = np.concatenate([cam, np.full((h, 4, 3), 255, np.uint8), panel], 1)
    cv2.putText(out, f"frame {frame}  t={session.frame_stamp_s[frame] - session.frame_stamp_s[0]:.1f}s", (6, 16),
                cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return out


def write_preview(folder: Path | str, frame: int, out_png: Path) -> Path:
    """Write the preview PNG of ``frame`` of the session in ``folder``; returns its path."""
    img = preview_image(Session.open(folder), frame)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out_png), img[:, :, ::-1]):
        raise NavvizError(f"{out_png}: could not write the PNG")
    return out_png
