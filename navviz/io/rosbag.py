"""``import_rosbag``: a ROS 1 bag, ROS 2 bag folder (sqlite3 / MCAP) or plain MCAP -> a session.

Two passes over the bag, both streamed: pass 1 (``bagstreams``) reads the light topics; pass 2
reads camera and laser in bag order, matches every selected camera message to the nearest scan
(holding at most the frames between two scans) and to the pose interpolated at its stamp, moves
the scan into the vehicle frame at the camera's stamp, and appends the frame to the
``SessionWriter``. Memory stays flat in the bag's length.

Frames: world = the pose frame placed on the globe by ``--origin`` (its (0, 0)) or fitted to an
RTK NavSatFix; vehicle = ``--vehicle-frame`` (REP-105 base_link / base_footprint: x forward,
y left, z up, best on the ground); camera = the optical frame of camera_info's header (REP-103
``*_optical_frame``: x right, y down, z forward, the session's camera convention).
"""

from __future__ import annotations

import struct
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from tqdm import tqdm

from navviz.io import ros1fast
from navviz.io.bagseek import chunk_messages
from navviz.io.bagstreams import LightStreams, fit_pose_frame, read_light_streams
from navviz.io.bagtopics import BAG_ERRORS, assign_roles, open_bag, topic_types
from navviz.io.errors import ImportInputError
from navviz.io.output import GpsNoise, ImportedStreams, MapSpec, finish_import, staged_folder
from navviz.io.rosmsgs import (
    CloudArrays,
    DecodedImage,
    RosMsg,
    cloud_layout,
    decode_cloud,
    decode_compressed,
    decode_raw,
    stamp_s,
)
from navviz.io.timematch import (
    T_between_planar,
    first_unsorted,
    median_rate_hz,
    nearest,
    pose_at,
    pose_gap_at,
    transform_points_fast,
)
from navviz.maps.geodesy import LocalFrame
from navviz.session import Calibration, LaserScan, SessionWriter
from navviz.session.manifest import ManifestError

MAX_RTK_RMS_M = 3.0


@dataclass(frozen=True)
class RosbagOptions:
    """How to read one bag (the ``navviz import rosbag`` flags)."""

    topics: dict[str, str] = field(default_factory=dict)  # role -> topic, overrides type matching
    vehicle_frame: str = "base_link"  # the vehicle frame of the tf tree
    origin_lat_lon: tuple[float, float] | None = None  # WGS84 of the pose frame's (0, 0)
    every: int = 1  # keep every K-th camera message
    start_s: float | None = None  # seconds from the bag's start
    end_s: float | None = None
    max_scan_offset_s: float = 0.1  # a frame whose nearest scan is further off in time is refused
    max_pose_gap_s: float = 0.5  # a frame between two poses further apart than this is refused
    gps_noise: GpsNoise = field(default_factory=GpsNoise)  # the low-cost GPS when the bag has none
    map_spec: MapSpec | None = None
    route_file: Path | None = None

    def __post_init__(self) -> None:
        if self.every < 1:
            raise ValueError(f"--every must be >= 1, got {self.every}")
        if self.start_s is not None and self.end_s is not None and self.end_s <= self.start_s:
            raise ValueError(f"--end {self.end_s} must be after --start {self.start_s}")


@dataclass
class _Scan:
    """A laser message held for matching (a view into the bag's chunk, kept until no frame can
    use it), decoded once, when the first frame uses it (scans no frame uses are never decoded)."""

    stamp_s: float
    msg: RosMsg | None
    cloud: CloudArrays | None = None

    def decoded(self) -> CloudArrays:
        if self.cloud is None:
            self.cloud, self.msg = decode_cloud(self.msg), None
        return self.cloud


@dataclass
class _Pass2:
    """State of the camera/laser pass."""

    path: Path
    roles: dict[str, str]
    light: LightStreams
    pose_t_list: list = field(default_factory=list)  # light.pose_stamp_s as floats, for bisect
    pose_rows: list = field(default_factory=list)  # the vehicle's (x, y, z, yaw unwrapped) tuples at them
    T_vehicle_laser: np.ndarray | None = None
    laser_frame: str = ""
    has_ring: bool = True
    scans: deque = field(default_factory=lambda: deque(maxlen=4))  # _Scan
    pending: deque = field(default_factory=deque)  # (stamp_s, DecodedImage)
    scan_stamps: list = field(default_factory=list)
    image_hw: tuple[int, int] | None = None
    dropped_no_pose: int = 0
    dropped_no_scan: int = 0
    fast: dict = field(default_factory=dict)  # topic -> in-place ROS 1 reader, or False once refused

    def __post_init__(self) -> None:
        self.pose_t_list = self.light.pose_stamp_s.tolist()
        p = self.light.poses_xyz_yaw  # only relative poses are used: the pose frame's placement does not matter
        self.pose_rows = [tuple(r) for r in np.c_[p[:, :3], np.unwrap(p[:, 3])].tolist()]


def _deserialize(st: _Pass2, reader: AnyReader, conn, raw: bytes | memoryview) -> RosMsg:  # noqa: ANN001
    """A camera or laser message: read in place (``ros1fast``) once its first message has shown
    the in-place reader to agree with rosbags' deserialiser, else deserialised by rosbags."""
    fast = st.fast.get(conn.topic)
    if fast:
        return fast(raw)
    msg = reader.deserialize(raw, conn.msgtype)  # type: ignore[arg-type]  # any buffer deserialises
    if fast is None:
        f = None if reader.is2 else ros1fast.READERS.get(conn.msgtype)
        try:
            ok = f is not None and ros1fast.agrees(f(raw), msg)
        except (ValueError, IndexError, struct.error, UnicodeDecodeError):
            ok = False
        st.fast[conn.topic] = f if ok else False
    return msg


def _decode_image(st: _Pass2, conn, msg) -> DecodedImage:
    try:
        img = decode_compressed(msg) if conn.msgtype.endswith("CompressedImage") else decode_raw(msg)
    except ValueError as exc:
        raise ImportInputError(st.path, conn.topic, str(exc)) from None
    if img.image_hw != st.light.info_hw:
        raise ImportInputError(st.path, conn.topic, f"images are {img.image_hw[1]}x{img.image_hw[0]}, camera_info "
                               f"{st.roles['camera_info']} says {st.light.info_hw[1]}x{st.light.info_hw[0]}")
    return img


def _laser_mount(st: _Pass2, frame_id: str, vehicle_frame: str) -> None:
    st.laser_frame = frame_id.lstrip("/")
    T = np.eye(4) if st.laser_frame == vehicle_frame else st.light.tf.static(vehicle_frame, st.laser_frame)
    if T is None:
        raise ImportInputError(st.path, st.roles["laser"], f"no /tf_static transform from {vehicle_frame!r} to the "
                               f"laser frame {st.laser_frame!r} (missing tf_static?)")
    st.T_vehicle_laser = T


def _emit(st: _Pass2, wr: SessionWriter, t: float, img: DecodedImage, opts: RosbagOptions) -> None:
    """Write one camera frame with its nearest scan moved into the vehicle frame at ``t``."""
    pt = st.light.pose_stamp_s
    if t < pt[0] or t > pt[-1]:
        st.dropped_no_pose += 1
        return
    gap = pose_gap_at(st.pose_t_list, t)
    if gap > opts.max_pose_gap_s:
        raise ImportInputError(st.path, st.light.pose_source, f"a {gap:.2f} s gap in the precise poses at "
                               f"t={t - pt[0]:.2f} s (limit {opts.max_pose_gap_s} s)")
    stamps = [s.stamp_s for s in st.scans]
    if len(stamps) == 0:
        raise ImportInputError(st.path, st.roles["laser"], "no message on the laser topic")
    j, off = nearest(stamps, t)
    if off > opts.max_scan_offset_s and (t < st.scan_stamps[0] or t > st.scan_stamps[-1]):
        st.dropped_no_scan += 1  # before the first or after the last scan: the laser was not on yet
        return
    if off > opts.max_scan_offset_s:
        raise ImportInputError(st.path, st.roles["laser"], f"the scan nearest the camera frame at t={t - pt[0]:.2f} s "
                               f"is {off:.3f} s away (limit {opts.max_scan_offset_s} s)")
    scan = st.scans[j]
    _write_frame(st, wr, t, img, _scan_at_frame(st, scan, t))


def _scan_at_frame(st: _Pass2, scan: _Scan, t: float) -> LaserScan:
    """A frame's scan, decoded and moved into the vehicle frame at the frame's stamp ``t`` (the
    vehicle moves between the scan's stamp and the camera's)."""
    assert st.T_vehicle_laser is not None  # set by the first scan
    p_frame, p_scan = (pose_at(st.pose_t_list, st.pose_rows, s) for s in (t, scan.stamp_s))
    T = T_between_planar(p_frame, p_scan) @ st.T_vehicle_laser
    try:
        cloud = scan.decoded()
    except ValueError as exc:
        raise ImportInputError(st.path, st.roles["laser"], str(exc)) from None
    pts = transform_points_fast(T, cloud.points_m)
    ring = cloud.ring if cloud.ring is not None else np.zeros(len(pts), np.uint8)
    return LaserScan(pts, cloud.intensity, ring)


def _write_frame(st: _Pass2, wr: SessionWriter, t: float, img: DecodedImage, laser: LaserScan) -> None:
    """Append a frame's image and points to the session."""
    try:
        if img.jpeg is not None:
            wr.add_frame_jpeg(t, img.jpeg, img.image_hw, laser)
        else:
            assert img.rgb is not None  # a DecodedImage holds a JPEG or RGB pixels
            wr.add_frame(t, img.rgb, laser)
    except ValueError as exc:
        raise ImportInputError(st.path, st.roles["camera"], f"frame at {t:.3f}: {exc}") from None


def _flush(st: _Pass2, wr: SessionWriter, opts: RosbagOptions, final: bool = False) -> None:
    while st.pending and (final or (st.scans and st.scans[-1].stamp_s >= st.pending[0][0])):
        t, img = st.pending.popleft()
        _emit(st, wr, t, img, opts)


def _camera_laser_pass(st: _Pass2, reader: AnyReader, wr: SessionWriter, opts: RosbagOptions,
                       tick: Callable[[], object]) -> int:
    """Camera and laser in bag order; ``tick()`` once a frame. Returns how many camera messages
    were selected."""
    cam, las = st.roles["camera"], st.roles["laser"]
    conns = [c for c in reader.connections if c.topic in (cam, las)]
    t0 = reader.start_time * 1e-9
    lo = -np.inf if opts.start_s is None else t0 + opts.start_s
    hi = np.inf if opts.end_s is None else t0 + opts.end_s
    k, last_cam, topic = -1, -np.inf, cam
    messages = chunk_messages(reader, conns)
    try:
        for conn, _, raw in messages:
            topic = conn.topic
            msg: RosMsg = _deserialize(st, reader, conn, raw)
            t = stamp_s(msg)
            if topic == las:
                if st.scans and t <= st.scans[-1].stamp_s:
                    raise ImportInputError(st.path, las, f"scan stamps go back in time at {t - t0:.3f} s (clock jump "
                                           f"or unsorted messages)")
                if st.T_vehicle_laser is None:
                    _laser_mount(st, msg.header.frame_id, opts.vehicle_frame)
                try:
                    st.has_ring = st.has_ring and "ring" in cloud_layout(msg)  # decoded when a frame uses it
                except ValueError as exc:
                    raise ImportInputError(st.path, las, str(exc)) from None
                st.scans.append(_Scan(t, msg))
                st.scan_stamps.append(t)
                _flush(st, wr, opts)
                continue
            if t <= last_cam:
                raise ImportInputError(st.path, cam, f"camera stamps go back in time at {t - t0:.3f} s (clock jump or "
                                       f"unsorted messages)")
            last_cam = t
            if not lo <= t <= hi:
                continue
            k += 1
            if k % opts.every:
                continue
            st.pending.append((t, _decode_image(st, conn, msg)))
            _flush(st, wr, opts)
            tick()
        _flush(st, wr, opts, final=True)
    except BAG_ERRORS as exc:
        if isinstance(exc, ImportInputError):
            raise
        raise ImportInputError(st.path, topic, f"truncated or corrupt bag while reading ({exc!r})") from None
    finally:
        messages.close()  # now, not when the collector finds it: its read-ahead thread ends with it
    return k + 1


def _place(path: Path, light: LightStreams, opts: RosbagOptions) -> tuple[LocalFrame, np.ndarray, dict]:
    """The session's local frame and the poses in it: ``--origin`` or the RTK fit."""
    if opts.origin_lat_lon is not None:
        return LocalFrame.from_origin(*opts.origin_lat_lon), light.poses_xyz_yaw, {"origin": "given"}
    if light.rtk is None:
        raise ImportInputError(path, "", "cannot place the drive on the globe: give --origin LAT,LON (the pose "
                               "frame's (0, 0)) or --topic rtk=TOPIC (a high-accuracy NavSatFix to fit it to)")
    try:
        frame, poses, theta, rms = fit_pose_frame(light.pose_stamp_s, light.poses_xyz_yaw, light.rtk)
    except ValueError as exc:
        raise ImportInputError(path, opts.topics.get("rtk", "rtk"), str(exc)) from None
    if rms > MAX_RTK_RMS_M:
        raise ImportInputError(path, opts.topics.get("rtk", "rtk"), f"the RTK fixes do not fit the precise poses "
                               f"(RMS {rms:.2f} m after the best rotation, limit {MAX_RTK_RMS_M} m)")
    return frame, poses, {"origin": "fitted to rtk", "rtk_fit_rms_m": round(rms, 4),
                          "rtk_fit_rotation_rad": round(theta, 6)}


def _calibration(path: Path, roles: dict[str, str], light: LightStreams, st: _Pass2, vehicle: str) -> Calibration:
    cam_frame = light.camera_frame
    T_vc = np.eye(4) if cam_frame == vehicle else light.tf.static(vehicle, cam_frame)
    if T_vc is None:
        raise ImportInputError(path, roles["camera_info"], f"no /tf_static transform from {vehicle!r} to the camera "
                               f"frame {cam_frame!r} (missing tf_static?)")
    if st.T_vehicle_laser is None:
        raise ImportInputError(path, roles["laser"], "no laser scan was read, so the laser's mount is unknown")
    try:
        return Calibration(light.K, light.dist, light.info_hw, T_vc, st.T_vehicle_laser)
    except ManifestError as exc:
        raise ImportInputError(path, "/tf_static", str(exc)) from None


def import_rosbag(path: Path | str, out: Path | str, opts: RosbagOptions, overwrite: bool = False,
                  progress: bool = False) -> dict:
    """Import one bag into a session at ``out``; returns a summary (frames, dropped, topics)."""
    path, out = Path(path), Path(out)
    with open_bag(path) as reader:
        roles = assign_roles(path, topic_types(reader), dict(opts.topics))
        light = read_light_streams(path, reader, roles, opts.vehicle_frame)
        frame, poses, placement = _place(path, light, opts)
        st = _Pass2(path, roles, light)
        with staged_folder(out, overwrite) as tmp, SessionWriter(tmp) as wr:
            total = sum(c.msgcount for c in reader.connections if c.topic == roles["camera"]) // opts.every
            with tqdm(total=total, desc="importing", unit="frame", disable=not progress) as bar:
                seen = _camera_laser_pass(st, reader, wr, opts, bar.update)
            if wr.frames == 0:
                raise ImportInputError(path, roles["camera"], f"no camera frame within the poses' time span "
                                       f"({seen} camera messages selected)")
            calib = _calibration(path, roles, light, st, opts.vehicle_frame)
            streams = _streams(path, roles, light, frame, poses, st, calib, wr, opts)
            streams.params.update(placement)
            finish_import(wr, out.name, "navviz.io.rosbag", path, streams, opts.map_spec, opts.route_file)
            frames = wr.frames
    return {"frames": frames, "dropped_no_pose": st.dropped_no_pose, "dropped_no_scan": st.dropped_no_scan,
            "roles": roles}


def _streams(path: Path, roles: dict[str, str], light: LightStreams, frame: LocalFrame, poses: np.ndarray,
             st: _Pass2, calib: Calibration, wr: SessionWriter, opts: RosbagOptions) -> ImportedStreams:
    """The non-frame streams, cut to the frames' span (plus a second each side)."""
    f0, f1 = wr.stamps_s[0] - 1.0, wr.stamps_s[-1] + 1.0
    keep = (light.pose_stamp_s >= f0) & (light.pose_stamp_s <= f1)
    pose_t, pose_v = light.pose_stamp_s[keep], poses[keep]
    params = {"topics": roles, "vehicle_frame": opts.vehicle_frame, "pose_source": light.pose_source,
              "every": opts.every, "start_s": opts.start_s, "end_s": opts.end_s,
              "laser_frame": st.laser_frame, "camera_frame": light.camera_frame,
              "ring": "from the cloud" if st.has_ring else "absent (0)", "dropped_frames_no_pose": st.dropped_no_pose,
              "dropped_frames_no_scan": st.dropped_no_scan}
    if light.gps is not None:
        g = (light.gps.stamp_s >= f0) & (light.gps.stamp_s <= f1)
        if not g.any():
            raise ImportInputError(path, roles["gps"], "no fix within the frames' time span")
        gps_t, gps_ll = light.gps.stamp_s[g], light.gps.lat_lon[g]
        params["gps"] = {"topic": roles["gps"], "dropped_no_fix": light.gps.dropped}
    else:
        gps_t, enu = opts.gps_noise.fixes(pose_t, pose_v[:, :2])
        gps_ll = frame.to_lat_lon(enu)
        params["gps"] = {"made_from": "precise poses", **opts.gps_noise.to_dict()}
    bad = first_unsorted(gps_t)
    if bad is not None:
        raise ImportInputError(path, roles.get("gps", "gps"), f"fix stamps go back in time at {bad}")
    rates = {"camera": median_rate_hz(wr.stamps_s), "laser": median_rate_hz(np.asarray(st.scan_stamps)),
             "gps": median_rate_hz(gps_t, 1.0), "pose": median_rate_hz(pose_t)}
    return ImportedStreams(frame, calib, pose_t, pose_v, gps_t, gps_ll, rates, params)
