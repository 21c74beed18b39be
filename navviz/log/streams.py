"""One ``log_<stream>(rec, ...)`` per stream of a reviewed drive, to an explicit Rerun recording.

Every function takes the ``rr.RecordingStream`` first (never the global one) and plain
arrays or the stages' frozen dataclasses (read by their documented fields), so the core
never imports rerun. Per-frame functions log at the recording's current time: call
``set_frame_time(rec, frame, stamp_s)`` first. Static streams are logged once.

Entity paths (timelines ``frame`` = camera frame index, sequence; ``time`` = the drive's
own timestamp, see ``set_frame_time``):

=================================  ======================  ======  ==========================================
entity                             archetype               when    what
=================================  ======================  ======  ==========================================
world                              ViewCoordinates         static  ENU, right-handed, z up (metres)
world/map                          Mesh3D (textured)       static  plan-view map laid on the ground
world/trajectory                   LineStrips3D            static  precise (D-GPS) trajectory T_r
world/gps_track                    LineStrips3D            static  low-cost GPS fixes, ENU
world/route                        LineStrips3D+Points3D   static  route points R_d (ENU)
world/dtw_links                    LineStrips3D            static  frame pose -> its DTW route point (subsampled)
world/route_point                  Points3D                frame   DTW-aligned route position of this frame
world/gps_fix                      Points3D                frame   GPS position used for the instruction
world/vehicle                      Transform3D             frame   vehicle pose in the world (x, y, z, yaw)
world/vehicle/laser                Points3D (class=ring)   frame   laser scan in the vehicle frame
world/vehicle/laser_mount          Transform3D             static  T_vehicle_laser
world/vehicle/camera               Transform3D+Pinhole     static  T_vehicle_camera, K, image size
world/vehicle/camera/image         EncodedImage (JPEG)     frame   camera image, the session's bytes as stored
world/vehicle/camera/path_prob     EncodedImage (PNG, L)   frame   predicted path probability x 255
world/vehicle/camera/path_overlay  EncodedImage (PNG,RGBA) frame   prediction overlay (alpha = probability)
world/vehicle/camera/path_mask     EncodedImage (PNG,RGBA) frame   real (weak-label) path mask overlay
world/vehicle/cost_map             Mesh3D                  frame   cost map surface, vertex colours by cost
world/vehicle/human_future         LineStrips3D            frame   the driver's next metres, vehicle frame
world/vehicle/planned_path         LineStrips3D            frame   path planned on the cost map
instruction/image                  EncodedImage (PNG)      frame   navigation instruction M (fake in label)
cost_map/image                     EncodedImage (PNG)      frame   potential, top-down (forward up, left left)
map/image                          EncodedImage (PNG)      static  plan-view map, pixels
map/route                          LineStrips2D            static  drawn route, map pixels
map/vehicle                        Points2D                frame   precise pose (green) and GPS (red), pixels
geo/gps                            GeoPoints               static  every GPS fix, WGS84
geo/route                          GeoLineStrings          static  route, WGS84
geo/vehicle                        GeoPoints               frame   vehicle, WGS84
metrics/<name>                     Scalars                 frame   per-frame metrics (iou, cover_rate ...)
events                             TextLog                 any     what the user did (pins, fakes, offsets ...)
=================================  ======================  ======  ==========================================
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import cv2
import numpy as np
import rerun as rr

from navviz.costmap import CostMap
from navviz.errors import NavvizError
from navviz.maps.geodesy import enu_to_lat_lon
from navviz.session import Calibration, Georef, LaserScan

WORLD = "world"
MAP_3D = "world/map"
TRAJECTORY = "world/trajectory"
GPS_TRACK = "world/gps_track"
ROUTE = "world/route"
DTW_LINKS = "world/dtw_links"
ROUTE_POINT = "world/route_point"
GPS_FIX = "world/gps_fix"
VEHICLE = "world/vehicle"
LASER = "world/vehicle/laser"
LASER_MOUNT = "world/vehicle/laser_mount"
CAMERA = "world/vehicle/camera"
CAMERA_IMAGE = "world/vehicle/camera/image"
PATH_PROB = "world/vehicle/camera/path_prob"
PATH_OVERLAY = "world/vehicle/camera/path_overlay"
PATH_MASK = "world/vehicle/camera/path_mask"
COST_MESH = "world/vehicle/cost_map"
HUMAN_FUTURE = "world/vehicle/human_future"
PLANNED_PATH = "world/vehicle/planned_path"
INSTRUCTION = "instruction/image"
COST_IMAGE = "cost_map/image"
MAP_IMAGE = "map/image"
MAP_ROUTE = "map/route"
MAP_VEHICLE = "map/vehicle"
GEO_GPS = "geo/gps"
GEO_ROUTE = "geo/route"
GEO_VEHICLE = "geo/vehicle"
METRICS = "metrics"
EVENTS = "events"
EVALUATION = "evaluation"  # navviz evaluate --rrd: metric series under it
WORST_DOC = "evaluation/worst"
WORST_LOG = "evaluation/worst_frames"
COMPLIANCE_LOG = "evaluation/compliance"

FRAME_TIMELINE = "frame"
TIME_TIMELINE = "time"
_EPOCH_THRESHOLD_S = 1e9  # stamps above this are Unix seconds (after 2001), below: drive-relative

_PREDICTION_RGB = (255, 0, 255)
_MASK_RGB = (0, 255, 0)
_RING_COLOURS = [(int(r), int(g), int(b)) for r, g, b in
                 cv2.applyColorMap(np.linspace(0, 255, 16).astype(np.uint8)[:, None], cv2.COLORMAP_TURBO)[:, 0, ::-1]]


# -- encoding helpers -------------------------------------------------------------------
def encode_png(image: np.ndarray) -> bytes:
    """PNG bytes of (H, W) uint8 grey, (H, W, 3) uint8 RGB or (H, W, 4) uint8 RGBA."""
    img = np.ascontiguousarray(image)
    if img.dtype != np.uint8 or img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[2] not in (3, 4)):
        raise ValueError(f"encode_png: expected (H, W[, 3|4]) uint8, got {img.shape} {img.dtype}")
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_RGB2BGR if img.shape[2] == 3 else cv2.COLOR_RGBA2BGRA)
    ok, buf = cv2.imencode(".png", img, [cv2.IMWRITE_PNG_COMPRESSION, 3])
    if not ok:
        raise ValueError("encode_png: PNG encoding failed")
    return buf.tobytes()


def _png(image: np.ndarray, draw_order: float | None = None, opacity: float | None = None) -> rr.EncodedImage:
    return rr.EncodedImage(contents=encode_png(image), media_type="image/png", draw_order=draw_order, opacity=opacity)


def overlay_rgba(alpha_01: np.ndarray, rgb: tuple[int, int, int], max_alpha: float = 0.6) -> np.ndarray:
    """(H, W, 4) uint8 RGBA of one colour whose alpha follows ``alpha_01: (H, W)`` in [0, 1]."""
    a = np.clip(np.asarray(alpha_01, dtype=np.float32), 0.0, 1.0)
    out = np.empty((*a.shape, 4), np.uint8)
    out[..., :3] = rgb
    out[..., 3] = np.round(a * (255.0 * max_alpha)).astype(np.uint8)
    return out


def _quat_yaw(yaw_rad: float) -> rr.Quaternion:
    return rr.Quaternion(xyzw=[0.0, 0.0, float(np.sin(yaw_rad / 2)), float(np.cos(yaw_rad / 2))])


def _xyz(xy: np.ndarray, z: float = 0.0) -> np.ndarray:
    """(N, 2) -> (N, 3) float32 at height ``z``."""
    xy = np.asarray(xy, dtype=np.float32).reshape(-1, 2)
    return np.concatenate([xy, np.full((len(xy), 1), z, np.float32)], 1)


# -- time -------------------------------------------------------------------------------
def time_is_epoch(stamp_s: float) -> bool:
    """Whether a drive's stamps are Unix seconds (logged as timestamps) or relative (durations)."""
    return float(stamp_s) > _EPOCH_THRESHOLD_S


def set_frame_time(rec: rr.RecordingStream, frame: int, stamp_s: float, epoch: bool | None = None) -> None:
    """Set timelines ``frame`` (sequence) and ``time`` (the drive's stamp, seconds) for what follows.

    ``epoch``: log ``time`` as a timestamp (Unix seconds) or a duration; None decides from the
    value (pass the same choice for a whole drive: a timeline keeps one type).
    """
    rec.set_time(FRAME_TIMELINE, sequence=int(frame))
    if epoch if epoch is not None else time_is_epoch(stamp_s):
        rec.set_time(TIME_TIMELINE, timestamp=float(stamp_s))
    else:
        rec.set_time(TIME_TIMELINE, duration=float(stamp_s))


# -- static streams ---------------------------------------------------------------------
def log_world(rec: rr.RecordingStream) -> None:
    """The world frame convention and the laser ring colours (static)."""
    rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    ctx = rr.AnnotationContext([(i, f"ring {i}", c) for i, c in enumerate(_RING_COLOURS)])
    rec.log(LASER, ctx, static=True)


def log_calibration(rec: rr.RecordingStream, calibration: Calibration) -> None:
    """Camera (Transform3D of the camera under the vehicle + Pinhole) and laser mount, static."""
    Tc, Tl = calibration.T_vehicle_camera, calibration.T_vehicle_laser
    h, w = calibration.image_hw
    rec.log(CAMERA, rr.Transform3D(translation=Tc[:3, 3], mat3x3=Tc[:3, :3]), static=True)
    rec.log(CAMERA, rr.Pinhole(image_from_camera=calibration.K, resolution=[w, h],
                               camera_xyz=rr.ViewCoordinates.RDF, image_plane_distance=2.0), static=True)
    rec.log(LASER_MOUNT, rr.Transform3D(translation=Tl[:3, 3], mat3x3=Tl[:3, :3]), static=True)
    rec.log(LASER_MOUNT, rr.TransformAxes3D(axis_length=0.5), static=True)


def log_trajectory(rec: rr.RecordingStream, poses_xyz_yaw: np.ndarray) -> None:
    """Precise trajectory T_r: ``poses_xyz_yaw: (P, 4)`` world ENU metres (+ yaw), static."""
    xyz = np.asarray(poses_xyz_yaw, dtype=np.float32)[:, :3]
    rec.log(TRAJECTORY, rr.LineStrips3D([xyz], colors=[(40, 200, 40)], radii=0.08), static=True)


def log_gps_track(rec: rr.RecordingStream, gps_enu_m: np.ndarray, gps_lat_lon: np.ndarray) -> None:
    """Low-cost GPS: ``gps_enu_m: (G, 2)`` as an ENU line, ``gps_lat_lon: (G, 2)`` as GeoPoints, static."""
    rec.log(GPS_TRACK, rr.LineStrips3D([_xyz(gps_enu_m, 0.1)], colors=[(230, 60, 40)], radii=0.05), static=True)
    rec.log(GEO_GPS, rr.GeoPoints(lat_lon=np.asarray(gps_lat_lon, np.float64), colors=[(230, 60, 40)],
                                  radii=rr.Radius.ui_points(3.0)), static=True)


def log_map(rec: rr.RecordingStream, map_rgb: np.ndarray, georef: Georef, in_3d: bool = True) -> None:
    """Plan-view map ``map_rgb: (H, W, 3) uint8`` as a 2D image and, with ``in_3d``, a textured
    ground quad placed by the georeference (static)."""
    rec.log(MAP_IMAGE, _png(map_rgb, draw_order=0.0), static=True)
    if not in_3d:
        return
    h, w = map_rgb.shape[:2]
    corners_px = np.array([[0, 0], [w, 0], [w, h], [0, h]], np.float64)
    verts = _xyz(georef.px_to_world(corners_px), -0.05)
    rec.log(MAP_3D, rr.Mesh3D(vertex_positions=verts, triangle_indices=[[0, 1, 2], [0, 2, 3]],
                              vertex_texcoords=[[0, 0], [1, 0], [1, 1], [0, 1]], albedo_texture=map_rgb),
            static=True)


def log_drawn_route(rec: rr.RecordingStream, points_px: np.ndarray) -> None:
    """The drawn route in map pixels ``points_px: (K, 2)`` on the 2D map (static)."""
    rec.log(MAP_ROUTE, rr.LineStrips2D([np.asarray(points_px, np.float32)], colors=[(30, 90, 255)],
                                       radii=rr.Radius.ui_points(2.0), draw_order=1.0), static=True)


def log_route_points(rec: rr.RecordingStream, route_xy_m: np.ndarray, origin_lat_lon: tuple[float, float]) -> None:
    """Route points R_d ``route_xy_m: (K, 2)`` world ENU as line + points, and on the geo map (static)."""
    xyz = _xyz(route_xy_m, 0.15)
    rec.log(ROUTE, rr.LineStrips3D([xyz], colors=[(30, 90, 255)], radii=0.1), static=True)
    rec.log(ROUTE, rr.Points3D(xyz, colors=[(30, 90, 255)], radii=0.15), static=True)
    rec.log(GEO_ROUTE, rr.GeoLineStrings(lat_lon=[enu_to_lat_lon(route_xy_m, origin_lat_lon)],
                                         colors=[(30, 90, 255)], radii=rr.Radius.ui_points(2.0)), static=True)


def log_dtw_links(rec: rr.RecordingStream, trajectory_xy_m: np.ndarray, aligned_xy_m: np.ndarray, every: int = 10) -> None:
    """DTW links: a segment from each ``every``-th frame's position ``trajectory_xy_m: (N, 2)`` to its
    aligned route position ``aligned_xy_m: (N, 2)`` (static; re-log after a re-solve)."""
    a, b = np.asarray(trajectory_xy_m)[::every], np.asarray(aligned_xy_m)[::every]
    strips = np.stack([_xyz(a, 0.12), _xyz(b, 0.12)], 1)
    rec.log(DTW_LINKS, rr.LineStrips3D(strips, colors=[(255, 170, 0)], radii=0.03), static=True)


# -- per-frame streams ------------------------------------------------------------------
def log_vehicle_pose(rec: rr.RecordingStream, pose_xyz_yaw: np.ndarray, georef: Georef | None = None) -> None:
    """Vehicle pose ``(x, y, z, yaw)`` world ENU metres / radians as the ``world/vehicle``
    transform; with ``georef`` also on the 2D map and the geo map."""
    x, y, z, yaw = (float(v) for v in pose_xyz_yaw)
    rec.log(VEHICLE, rr.Transform3D(translation=[x, y, z], quaternion=_quat_yaw(yaw)))
    if georef is not None:
        rec.log(GEO_VEHICLE, rr.GeoPoints(lat_lon=enu_to_lat_lon(np.array([[x, y]]), georef.origin_lat_lon),
                                          colors=[(40, 200, 40)], radii=rr.Radius.ui_points(6.0)))


def log_map_positions(rec: rr.RecordingStream, georef: Georef, pose_xy_m: np.ndarray, gps_xy_m: np.ndarray) -> None:
    """Precise (green) and GPS (red) positions ``(2,)`` ENU metres on the 2D map, in pixels."""
    px = georef.world_to_px(np.stack([np.asarray(pose_xy_m, float)[:2], np.asarray(gps_xy_m, float)[:2]]))
    rec.log(MAP_VEHICLE, rr.Points2D(px, colors=[(40, 200, 40), (230, 60, 40)], radii=rr.Radius.ui_points(5.0),
                                     labels=["pose", "gps"], draw_order=2.0))


def log_gps_fix(rec: rr.RecordingStream, gps_xy_m: np.ndarray) -> None:
    """The GPS position ``(2,)`` ENU metres that the instruction was rendered around."""
    rec.log(GPS_FIX, rr.Points3D(_xyz(gps_xy_m, 0.2), colors=[(230, 60, 40)], radii=0.4))


def log_route_point(rec: rr.RecordingStream, aligned_xy_m: np.ndarray) -> None:
    """This frame's DTW-aligned route position ``(2,)`` ENU metres."""
    rec.log(ROUTE_POINT, rr.Points3D(_xyz(aligned_xy_m, 0.2), colors=[(255, 170, 0)], radii=0.4))


def log_camera_image(rec: rr.RecordingStream, jpeg: bytes) -> None:
    """Camera image: the session's JPEG bytes as stored (no re-encoding)."""
    if len(jpeg) < 4 or jpeg[:2] != b"\xff\xd8":
        raise NavvizError("log_camera_image: expected JPEG bytes")
    rec.log(CAMERA_IMAGE, rr.EncodedImage(contents=jpeg, media_type="image/jpeg", draw_order=0.0))


def log_laser(rec: rr.RecordingStream, scan: LaserScan, stride: int = 1) -> None:
    """Laser scan in the vehicle frame (every ``stride``-th point), coloured by ring."""
    pts = np.asarray(scan.points_vehicle_m, np.float32)[::stride]
    rec.log(LASER, rr.Points3D(pts, class_ids=np.asarray(scan.ring, np.uint16)[::stride], radii=0.03))


def log_instruction(rec: rr.RecordingStream, image_rgb: np.ndarray, fake: str | None = None) -> None:
    """Navigation instruction M ``image_rgb: (S, S, 3) uint8`` (PNG: map lines stay crisp)."""
    rec.log(INSTRUCTION, _png(np.asarray(image_rgb, np.uint8)), rr.AnyValues(fake=fake or "none"))


def log_path_prediction(rec: rr.RecordingStream, path_prob: np.ndarray) -> None:
    """Predicted path ``path_prob: (H, W) float32`` in [0, 1]: grey PNG (x 255) and an RGBA overlay."""
    p = np.clip(np.asarray(path_prob, np.float32), 0.0, 1.0)
    rec.log(PATH_PROB, _png(np.round(p * 255).astype(np.uint8), draw_order=1.0, opacity=0.0))
    rec.log(PATH_OVERLAY, _png(overlay_rgba(p, _PREDICTION_RGB), draw_order=3.0))


def log_path_mask(rec: rr.RecordingStream, path_mask: np.ndarray) -> None:
    """Real (weak-label) path ``path_mask: (H, W) bool`` as a green RGBA overlay."""
    rec.log(PATH_MASK, _png(overlay_rgba(np.asarray(path_mask, bool).astype(np.float32), _MASK_RGB, 0.4),
                            draw_order=2.0))


def cost_map_image(potential: np.ndarray, known: np.ndarray | None = None) -> np.ndarray:
    """Top-down RGB (forward up, vehicle-left on the left) of ``potential: (X, Y)`` in [0, 1],
    axis 0 = x forward, axis 1 = y left, both increasing; unknown cells grey."""
    u8 = np.round(np.clip(np.asarray(potential, np.float32), 0, 1) * 255).astype(np.uint8)
    rgb = cv2.applyColorMap(u8, cv2.COLORMAP_VIRIDIS)[..., ::-1].copy()
    if known is not None:
        rgb[~np.asarray(known, bool)] = 128
    return np.ascontiguousarray(rgb[::-1, ::-1])


def grid_mesh(vertices: np.ndarray, colors: np.ndarray | None, shape: tuple[int, int], stride: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Every ``stride``-th row and column of a height-field mesh whose ``vertices: (X*Y, 3)`` lie
    on an (X, Y) grid in row-major order (``cost_map_mesh``): (vertices, faces (F, 3) uint32,
    colours) of the coarser grid, two triangles per quad, counter-clockwise from above."""
    X, Y = shape
    v = np.asarray(vertices, np.float32).reshape(X, Y, 3)[::stride, ::stride]
    c = None if colors is None else np.asarray(colors, np.uint8).reshape(X, Y, -1)[::stride, ::stride]
    x, y = v.shape[:2]
    i = np.arange(x * y, dtype=np.uint32).reshape(x, y)
    a, b, cc, d = i[:-1, :-1].ravel(), i[1:, :-1].ravel(), i[1:, 1:].ravel(), i[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, cc], 1), np.stack([a, cc, d], 1)])
    return v.reshape(-1, 3), faces, None if c is None else c.reshape(x * y, -1)


def log_cost_map(rec: rr.RecordingStream, cost_map: CostMap, mesh: Any | None = None,
                 image_rgb: np.ndarray | None = None, mesh_stride: int = 1) -> None:
    """Cost map (``CostMap``: ``potential``, ``known``) as a top-down image (``image_rgb: (h, w, 3)
    uint8`` if given, e.g. ``render_cost_map``, else the potential) and, given ``mesh``
    (``vertices (V, 3)``, ``faces (F, 3)``, ``visual.vertex_colors (V, 4)``, vehicle frame, e.g.
    ``cost_map_mesh(cost_map)``), as a 3D surface under the vehicle. A mesh with one vertex per
    cell is logged on every ``mesh_stride``-th row and column (it is the biggest stream: a
    150 x 150 grid is ~0.9 MB a frame at stride 1, ~0.1 MB at stride 3)."""
    img = image_rgb if image_rgb is not None else cost_map_image(cost_map.potential, cost_map.known)
    rec.log(COST_IMAGE, _png(np.asarray(img, np.uint8)))
    if mesh is None:
        return
    colors = getattr(getattr(mesh, "visual", None), "vertex_colors", None)
    verts, faces = np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces, np.uint32)
    shape = tuple(np.shape(cost_map.potential))
    if mesh_stride > 1 and len(verts) == shape[0] * shape[1]:
        verts, faces, colors = grid_mesh(verts, colors, shape, mesh_stride)
    rec.log(COST_MESH, rr.Mesh3D(vertex_positions=verts, triangle_indices=faces,
                                 vertex_colors=None if colors is None else np.asarray(colors, np.uint8)))


def _vehicle_line(rec: rr.RecordingStream, path: str, xy_vehicle_m: np.ndarray, rgb: tuple[int, int, int]) -> None:
    xy = np.asarray(xy_vehicle_m, np.float32).reshape(-1, 2)
    if len(xy) < 2:
        rec.log(path, rr.Clear(recursive=False))
        return
    rec.log(path, rr.LineStrips3D([_xyz(xy, 0.05)], colors=[rgb], radii=0.12))


def log_human_future(rec: rr.RecordingStream, xy_vehicle_m: np.ndarray) -> None:
    """The driver's future trajectory ``xy_vehicle_m: (n, 2)`` in this frame's vehicle frame."""
    _vehicle_line(rec, HUMAN_FUTURE, xy_vehicle_m, (40, 200, 40))


def log_planned_path(rec: rr.RecordingStream, xy_vehicle_m: np.ndarray) -> None:
    """Path planned on the cost map ``xy_vehicle_m: (n, 2)`` (``PlannedPath.xy_vehicle_m``)."""
    _vehicle_line(rec, PLANNED_PATH, xy_vehicle_m, (255, 0, 255))


def log_metrics(rec: rr.RecordingStream, metrics: Mapping[str, float], prefix: str = METRICS) -> None:
    """Per-frame metrics as ``<prefix>/<name>`` Scalars (NaN values are skipped, not plotted as 0)."""
    for name, value in metrics.items():
        v = float(value)
        if np.isfinite(v):
            rec.log(f"{prefix}/{name}", rr.Scalars(v))


def format_event(kind: str, **fields: Any) -> str:
    """``kind`` and ``key=value`` pairs in one line (sorted keys, floats to 3 decimals)."""
    parts = [f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in sorted(fields.items())]
    return " ".join([kind, *parts])


def log_event(rec: rr.RecordingStream, kind: str, **fields: Any) -> None:
    """A user action (``pin_added``, ``instruction_injected``, ``offset_changed``,
    ``model_switched`` ...) as one TextLog line at the current time, fields as ``key=value``."""
    if not kind or not kind.replace("_", "").isalnum():
        raise NavvizError(f"log_event: kind must be a word like 'pin_added', got {kind!r}")
    rec.log(EVENTS, rr.TextLog(format_event(kind, **fields), level=rr.TextLogLevel.INFO))
