"""Opening a navviz recording and logging whole frames of a session into it.

A recording always has a sink from the start (a file and/or a live gRPC server): without
one, rerun keeps everything in memory, so ``new_recording`` refuses to make one.
``log_session_static`` logs what does not change over a drive; ``log_frame`` logs one
frame with whatever the stages computed for it (``LoggedFrame``, all fields optional), so
the export, the evaluation and the web tool's record toggle log the same entities.
"""

from __future__ import annotations

import uuid
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from navviz import __version__
from navviz.errors import NavvizError
from navviz.log import streams as S
from navviz.log.blueprint import build_blueprint
from navviz.session import Session

APPLICATION_ID = "navviz"


def new_recording(
    name: str,
    *,
    rrd_path: Path | str | None = None,
    grpc_url: str | None = None,
    blueprint: rrb.Blueprint | None = None,
    log_time: bool = False,
    recording_id: str | None = None,
) -> rr.RecordingStream:
    """A recording streaming to ``rrd_path`` and/or a live server at ``grpc_url``
    (``rerun+http://127.0.0.1:PORT/proxy``), with the default blueprint unless one is given.

    ``log_time`` adds rerun's wall-clock ``log_time`` timeline (useful when recording a UI
    session; off for exports so files are smaller and reproducible).
    """
    sinks: list[Any] = []
    if rrd_path is not None:
        path = Path(rrd_path)
        if path.is_dir():
            raise NavvizError(f"{path}: is a folder; give an .rrd file path")
        path.parent.mkdir(parents=True, exist_ok=True)
        sinks.append(rr.FileSink(str(path)))
    if grpc_url is not None:
        sinks.append(rr.GrpcSink(grpc_url))
    if not sinks:
        raise NavvizError("new_recording: give rrd_path and/or grpc_url (rerun would buffer all data in memory)")
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id or uuid.uuid4().hex)
    rec.set_sinks(*sinks, default_blueprint=blueprint or build_blueprint())
    rec.send_recording_name(name)
    rec.send_property("navviz", rr.AnyValues(navviz_version=__version__, rerun_sdk_version=rr.__version__))
    rec.set_log_time_enabled(log_time)
    return rec


def close_recording(rec: rr.RecordingStream) -> None:
    """Flush everything and close the sinks (an .rrd gets its footer and is complete)."""
    rec.flush()
    rec.disconnect()


@dataclass(frozen=True)
class LoggedFrame:
    """What the stages computed for one frame; None means "not computed, not logged".

    instruction_rgb: (S, S, 3) uint8; fake: "straight" | "left" | "right" | None;
    instruction_xy_m: (2,) ENU position the instruction was rendered around (GPS + offset);
    aligned_xy_m: (2,) DTW-aligned route position; path_prob: (H, W) float32 in [0, 1];
    path_mask: (H, W) bool real path; cost_map: a ``CostMap``; cost_mesh: its trimesh;
    cost_image_rgb: (h, w, 3) uint8 top view to show instead of the plain potential;
    human_future_xy_vehicle_m / planned_xy_vehicle_m: (n, 2) vehicle frame;
    metrics: name -> value.
    """

    instruction_rgb: np.ndarray | None = None
    fake: str | None = None
    instruction_xy_m: np.ndarray | None = None
    aligned_xy_m: np.ndarray | None = None
    path_prob: np.ndarray | None = None
    path_mask: np.ndarray | None = None
    cost_map: Any | None = None
    cost_mesh: Any | None = None
    cost_image_rgb: np.ndarray | None = None
    human_future_xy_vehicle_m: np.ndarray | None = None
    planned_xy_vehicle_m: np.ndarray | None = None
    metrics: Mapping[str, float] = field(default_factory=dict)


def log_session_static(
    rec: rr.RecordingStream,
    session: Session,
    route_xy_m: np.ndarray | None = None,
    alignment_xy_m: np.ndarray | None = None,
    map_in_3d: bool = True,
    dtw_link_every: int = 10,
) -> None:
    """Everything of a drive that does not change per frame: world convention, calibration,
    trajectory, GPS track, map, drawn route, and (given) route points and DTW links."""
    georef = session.manifest.georef
    S.log_world(rec)
    S.log_calibration(rec, session.manifest.calibration)
    S.log_trajectory(rec, np.asarray(session.poses_xyz_yaw))
    S.log_gps_track(rec, np.asarray(session.gps_enu_m), np.asarray(session.gps_lat_lon))
    S.log_map(rec, session.map_image, georef, in_3d=map_in_3d)
    S.log_drawn_route(rec, session.route.points_px)
    if route_xy_m is not None:
        S.log_route_points(rec, route_xy_m, georef.origin_lat_lon)
    if alignment_xy_m is not None:
        traj = session.pose_at_frames()[:, :2]
        S.log_dtw_links(rec, traj, alignment_xy_m, every=dtw_link_every)


def log_frame(
    rec: rr.RecordingStream,
    session: Session,
    frame: int,
    products: LoggedFrame = LoggedFrame(),
    laser_stride: int = 1,
    epoch: bool | None = None,
    mesh_stride: int = 3,
) -> None:
    """Log frame ``frame`` of ``session``: time, pose, camera JPEG, laser, map positions, then
    every product that is not None. ``epoch``: see ``streams.set_frame_time``; strides: see
    ``streams.log_laser`` and ``streams.log_cost_map``."""
    stamp = float(session.frame_stamp_s[frame])
    if epoch is None:
        epoch = S.time_is_epoch(float(session.frame_stamp_s[0]))
    S.set_frame_time(rec, frame, stamp, epoch)
    georef = session.manifest.georef
    pose = session.pose_at_frames(np.array([frame]))[0]
    gps = session.gps_at_frames(np.array([frame]))[0]
    S.log_vehicle_pose(rec, pose, georef)
    S.log_map_positions(rec, georef, pose[:2], gps if products.instruction_xy_m is None else products.instruction_xy_m)
    S.log_camera_image(rec, session.image_jpeg(frame))
    S.log_laser(rec, session.laser(frame), stride=laser_stride)
    _log_products(rec, products, mesh_stride)


def _log_products(rec: rr.RecordingStream, p: LoggedFrame, mesh_stride: int) -> None:
    if p.instruction_rgb is not None:
        S.log_instruction(rec, p.instruction_rgb, p.fake)
    if p.instruction_xy_m is not None:
        S.log_gps_fix(rec, p.instruction_xy_m)
    if p.aligned_xy_m is not None:
        S.log_route_point(rec, p.aligned_xy_m)
    if p.path_prob is not None:
        S.log_path_prediction(rec, p.path_prob)
    if p.path_mask is not None:
        S.log_path_mask(rec, p.path_mask)
    if p.cost_map is not None:
        S.log_cost_map(rec, p.cost_map, p.cost_mesh, p.cost_image_rgb, mesh_stride)
    if p.human_future_xy_vehicle_m is not None:
        S.log_human_future(rec, p.human_future_xy_vehicle_m)
    if p.planned_xy_vehicle_m is not None:
        S.log_planned_path(rec, p.planned_xy_vehicle_m)
    if p.metrics:
        S.log_metrics(rec, p.metrics)
