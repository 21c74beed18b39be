"""Pass 1 of a bag import: the light topics (tf, poses, fixes, camera_info) into arrays.

Precise poses come from a ``nav_msgs/Odometry`` topic (its pose, moved to the vehicle frame
through /tf_static when its child frame differs) or from the /tf chain ``map`` (or ``odom``)
-> vehicle frame. Fixes with status NO_FIX are dropped; a NaN fix that claims a fix is refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from navviz.io.bagseek import small_messages
from navviz.io.bagtopics import BAG_ERRORS, tf_topics, topic_types
from navviz.io.errors import ImportInputError
from navviz.io.rosmsgs import RosMsg, camera_info, odometry_fast, stamp_s, transform_T
from navviz.io.tftree import TfTree
from navviz.io.timematch import first_unsorted, interp_xyz_yaw
from navviz.maps.geodesy import LocalFrame

POSE_ROOTS = ("map", "odom", "world")


@dataclass(frozen=True)
class Fixes:
    """NavSatFix stream: ``stamp_s (G,)``, ``lat_lon (G, 2)`` degrees; ``dropped`` no-fix messages."""

    stamp_s: np.ndarray
    lat_lon: np.ndarray
    dropped: int


@dataclass(frozen=True)
class LightStreams:
    """Everything pass 1 reads: the tf tree, camera intrinsics and its frame, poses, fixes."""

    tf: TfTree
    K: np.ndarray
    dist: np.ndarray
    info_hw: tuple[int, int]
    camera_frame: str
    pose_stamp_s: np.ndarray
    poses_xyz_yaw: np.ndarray  # (P, 4) vehicle in the pose frame
    pose_source: str
    gps: Fixes | None
    rtk: Fixes | None


def _fixes(path: Path, topic: str, rows: list[tuple[float, float, float, int]]) -> Fixes:
    kept, dropped = [], 0
    for i, (t, lat, lon, status) in enumerate(rows):
        if status < 0:
            dropped += 1
            continue
        if not (np.isfinite(lat) and np.isfinite(lon) and abs(lat) <= 90 and abs(lon) <= 180):
            raise ImportInputError(path, topic, f"message {i} claims a fix (status {status}) but its latitude, "
                                   f"longitude is {lat}, {lon}")
        kept.append((t, lat, lon))
    if not kept:
        raise ImportInputError(path, topic, f"no usable fix ({dropped} messages without one)")
    a = np.array(kept)
    bad = first_unsorted(a[:, 0])
    if bad is not None:
        raise ImportInputError(path, topic, f"stamps go back in time at fix {bad} (clock jump or unsorted messages)")
    return Fixes(a[:, 0], a[:, 1:], dropped)


def _pose7(pose: RosMsg) -> np.ndarray:
    """geometry_msgs/Pose -> (7,) x y z qx qy qz qw."""
    o, p = pose.orientation, pose.position
    return np.array([p.x, p.y, p.z, o.x, o.y, o.z, o.w], np.float64)


def _odometry(reader: AnyReader, conn, raw: bytes, out: dict) -> tuple[float, np.ndarray]:  # noqa: ANN001
    """(stamp_s, pose (7,)) of one Odometry: read in place after the first message has
    confirmed the in-place reader against rosbags' deserialiser."""
    if out.get("odom_fast", True) and out["odom_child"] is not None:
        got = odometry_fast(raw, reader.is2)
        if got is not None:
            return got
    msg: RosMsg = reader.deserialize(raw, conn.msgtype)
    t, p7 = stamp_s(msg), _pose7(msg.pose.pose)
    if out["odom_child"] is None:
        out["odom_child"], out["odom_frame"] = msg.child_frame_id, msg.header.frame_id
        got = odometry_fast(raw, reader.is2)
        out["odom_fast"] = got is not None and abs(got[0] - t) < 1e-9 and np.array_equal(got[1], p7)
    return t, p7


def _xyz_yaw_of_pose7(path: Path, topic: str, p7: np.ndarray, T_child_vehicle: np.ndarray) -> np.ndarray:
    """``(N, 7)`` parent <- child poses -> ``(N, 4)`` x, y, z, yaw of the vehicle, all at once
    (a per-message 4x4 product costs more than reading the message)."""
    q = p7[:, 3:]
    norm = np.linalg.norm(q, axis=1)
    bad = np.flatnonzero(~np.isfinite(norm) | (norm < 1e-9))
    if len(bad):
        raise ImportInputError(path, topic, f"message {bad[0]}: quaternion {q[bad[0]].tolist()} is not a rotation")
    x, y, z, w = (q / norm[:, None]).T
    R = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], 1)
    R_pv = R @ T_child_vehicle[:3, :3]
    xyz = p7[:, :3] + R @ T_child_vehicle[:3, 3]
    return np.c_[xyz, np.arctan2(R_pv[:, 1, 0], R_pv[:, 0, 0])]


def _read_light(path: Path, reader: AnyReader, roles: dict[str, str]) -> dict:
    """One pass over the light topics; returns the raw rows per kind."""
    types = topic_types(reader)
    static_topics, dyn_topics = tf_topics(types)
    wanted = {roles[r] for r in ("camera_info", "pose", "gps", "rtk") if r in roles} | set(static_topics) | set(dyn_topics)
    out: dict = {"tf": TfTree(), "info": None, "odom": [], "gps": [], "rtk": [], "odom_child": None, "odom_frame": None}
    conns = [c for c in reader.connections if c.topic in wanted]
    topic = ""
    try:
        for conn, _, raw in small_messages(reader, conns):
            topic = conn.topic
            if topic == roles["camera_info"]:
                if out["info"] is None:
                    out["info"] = reader.deserialize(raw, conn.msgtype)
                continue
            if topic == roles.get("pose"):
                out["odom"].append(_odometry(reader, conn, raw, out))
                continue
            msg: RosMsg = reader.deserialize(raw, conn.msgtype)
            if topic in static_topics or topic in dyn_topics:
                for tr in msg.transforms:
                    T = transform_T(tr.transform)
                    if topic in static_topics:
                        out["tf"].add_static(tr.header.frame_id, tr.child_frame_id, T)
                    else:
                        out["tf"].add_moving(tr.header.frame_id, tr.child_frame_id, stamp_s(tr), T)
            else:
                key = "gps" if topic == roles.get("gps") else "rtk"
                out[key].append((stamp_s(msg), float(msg.latitude), float(msg.longitude), int(msg.status.status)))
    except BAG_ERRORS as exc:
        raise ImportInputError(path, topic, f"truncated or corrupt bag while reading ({exc!r})") from None
    return out


def _odometry_poses(path: Path, topic: str, rows: list, child: str, tf: TfTree,
                    vehicle_frame: str) -> tuple[np.ndarray, np.ndarray]:
    T_child_vehicle: np.ndarray | None = np.eye(4)
    if child.lstrip("/") != vehicle_frame:
        T_child_vehicle = tf.static(child, vehicle_frame)
        if T_child_vehicle is None:
            raise ImportInputError(path, topic, f"odometry child frame {child!r} has no /tf_static link to "
                                   f"the vehicle frame {vehicle_frame!r} (set --vehicle-frame?)")
    assert T_child_vehicle is not None
    t = np.array([r[0] for r in rows])
    return t, _xyz_yaw_of_pose7(path, topic, np.array([r[1] for r in rows]).reshape(-1, 7), T_child_vehicle)


def _tf_poses(path: Path, tf: TfTree, vehicle_frame: str) -> tuple[np.ndarray, np.ndarray, str]:
    for root in POSE_ROOTS:
        for (_, child) in list(tf.moving):
            T_child_vehicle = np.eye(4) if child == vehicle_frame else tf.static(child, vehicle_frame)
            got = tf.dynamic_chain(root, child) if T_child_vehicle is not None else None
            if got is not None and T_child_vehicle is not None:
                t, xyz_yaw = got
                c, s = np.cos(xyz_yaw[:, 3]), np.sin(xyz_yaw[:, 3])
                off = T_child_vehicle[:3, 3]
                xyz_yaw = xyz_yaw.copy()
                xyz_yaw[:, 0] += c * off[0] - s * off[1]
                xyz_yaw[:, 1] += s * off[0] + c * off[1]
                xyz_yaw[:, 2] += off[2]
                xyz_yaw[:, 3] += np.arctan2(T_child_vehicle[1, 0], T_child_vehicle[0, 0])
                return t, xyz_yaw, f"/tf {root} -> {vehicle_frame}"
    raise ImportInputError(path, "", f"no precise pose: no nav_msgs/Odometry topic and no /tf chain "
                           f"{' or '.join(POSE_ROOTS)} -> {vehicle_frame!r} (set --topic pose=... or --vehicle-frame)")


def read_light_streams(path: Path, reader: AnyReader, roles: dict[str, str], vehicle_frame: str) -> LightStreams:
    """Pass 1: read and check tf, camera_info, precise poses and fixes."""
    raw = _read_light(path, reader, roles)
    info = raw["info"]
    if info is None:
        raise ImportInputError(path, roles["camera_info"], "no message on the camera_info topic")
    try:
        K, dist, hw = camera_info(info)
    except ValueError as exc:
        raise ImportInputError(path, roles["camera_info"], str(exc)) from None
    if raw["odom"]:
        t, poses = _odometry_poses(path, roles["pose"], raw["odom"], raw["odom_child"], raw["tf"], vehicle_frame)
        source = f"{roles['pose']} ({raw['odom_frame']} -> {vehicle_frame})"
    else:
        t, poses, source = _tf_poses(path, raw["tf"], vehicle_frame)
    bad = first_unsorted(t)
    if bad is not None:
        raise ImportInputError(path, roles.get("pose", "/tf"), f"pose stamps go back in time at message {bad} "
                               f"(clock jump or unsorted messages)")
    gps = _fixes(path, roles["gps"], raw["gps"]) if raw["gps"] else None
    rtk = _fixes(path, roles["rtk"], raw["rtk"]) if raw["rtk"] else None
    if "gps" in roles and gps is None:
        raise ImportInputError(path, roles["gps"], "no message on the gps topic")
    return LightStreams(raw["tf"], K, dist, hw, str(info.header.frame_id).lstrip("/"), t, poses, source, gps, rtk)


def fit_pose_frame(pose_t: np.ndarray, poses: np.ndarray, rtk: Fixes) -> tuple[LocalFrame, np.ndarray, float, float]:
    """Rigid 2D fit of the pose frame onto the RTK fixes: the local frame at the fixes' mean
    (the session's origin), the ``(P, 4)`` poses in it, the rotation applied (radians) and the
    RMS residual (metres)."""
    inside = (rtk.stamp_s >= pose_t[0]) & (rtk.stamp_s <= pose_t[-1])
    if inside.sum() < 3:
        raise ValueError(f"only {int(inside.sum())} RTK fixes fall within the poses' time span (need 3)")
    ll = rtk.lat_lon[inside]
    frame = LocalFrame.from_origin(float(ll[:, 0].mean()), float(ll[:, 1].mean()))
    dst = frame.to_enu(ll)
    src = interp_xyz_yaw(pose_t, poses, rtk.stamp_s[inside])[:, :2]
    ms, md = src.mean(0), dst.mean(0)
    H = (src - ms).T @ (dst - md)
    theta = float(np.arctan2(H[0, 1] - H[1, 0], H[0, 0] + H[1, 1]))
    if np.ptp(src, axis=0).max() < 5.0:
        theta = 0.0  # the drive barely moves: rotation is unobservable, keep the pose frame's
    R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    tr = md - R @ ms
    rms = float(np.sqrt(np.mean(np.sum((src @ R.T + tr - dst) ** 2, 1))))
    out = poses.copy()
    out[:, :2] = poses[:, :2] @ R.T + tr
    out[:, 3] = (poses[:, 3] + theta + np.pi) % (2 * np.pi) - np.pi
    return frame, out, theta, rms
