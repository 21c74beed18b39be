"""Write a navviz session out as a ROS bag with rosbags' own writers (ROS 1, ROS 2 sqlite3 / MCAP).

The bag carries what a real robot records: CompressedImage (or raw Image) in the camera optical
frame, CameraInfo, PointCloud2 in the laser's own frame (fields in a non-standard order with
padding), Odometry map -> base_link (or the /tf chain map -> odom -> base_link), NavSatFix,
and /tf_static for the mounts. Every ``spoil`` knob breaks one thing for the bad-input tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.msg import get_types_from_msg

from navviz.geometry import T_world_vehicle, invert_T
from navviz.session import Session

FORMATS = ("ros1", "ros2-sqlite3", "ros2-mcap", "mcap")
CAM, INFO, LASER, ODOM, GPS, RTK = "/camera/image/compressed", "/camera/camera_info", "/velodyne_points", "/odom", \
    "/gps/fix", "/rtk/fix"


@dataclass(frozen=True)
class BagSpec:
    fmt: str = "ros1"
    raw_image: str | None = None  # "rgb8" / "bgr8" / "mono8": sensor_msgs/Image instead of the JPEG
    float64: bool = False  # PointCloud2 x/y/z as float64
    pose_via_tf: bool = False  # /tf map -> odom -> base_link instead of /odom
    rtk: bool = False  # also an RTK NavSatFix (the exact poses' lat/lon)
    no_ring: bool = False  # PointCloud2 without a ring field
    spoil: str | None = None  # no_camera, two_cameras, no_xyz, no_tf_static, unsorted, nan_fix, pose_gap


def _quat(R: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix (via cv2 axis-angle, robust at any angle)."""
    rvec = cv2.Rodrigues(np.asarray(R, np.float64))[0].ravel()
    ang = float(np.linalg.norm(rvec))
    ax = rvec / ang if ang > 1e-12 else np.array([0.0, 0.0, 1.0])
    s = np.sin(ang / 2)
    return float(ax[0] * s), float(ax[1] * s), float(ax[2] * s), float(np.cos(ang / 2))


class _Msgs:
    """Message builders for one typestore (ROS 1 and ROS 2 differ in Header and CameraInfo)."""

    def __init__(self, ros1: bool) -> None:
        self.ros1 = ros1
        self.ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
        if "tf2_msgs/msg/TFMessage" not in self.ts.types:
            self.ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
        self.T = self.ts.types

    def ser(self, msg: object, msgtype: str) -> bytes:
        return self.ts.serialize_ros1(msg, msgtype) if self.ros1 else self.ts.serialize_cdr(msg, msgtype)

    def header(self, t: float, frame: str) -> object:
        sec = int(np.floor(t))
        stamp = self.T["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((t - sec) * 1e9)))
        H = self.T["std_msgs/msg/Header"]
        return H(seq=0, stamp=stamp, frame_id=frame) if self.ros1 else H(stamp=stamp, frame_id=frame)

    def transform(self, t: float, parent: str, child: str, T: np.ndarray) -> object:
        g = self.T
        q = _quat(T[:3, :3])
        tr = g["geometry_msgs/msg/Transform"](
            translation=g["geometry_msgs/msg/Vector3"](x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
            rotation=g["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]))
        return g["geometry_msgs/msg/TransformStamped"](header=self.header(t, parent), child_frame_id=child, transform=tr)

    def tf(self, transforms: list) -> object:
        return self.T["tf2_msgs/msg/TFMessage"](transforms=transforms)

    def camera_info(self, t: float, K: np.ndarray, dist: np.ndarray, hw: tuple[int, int]) -> object:
        g = self.T
        roi = g["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
        P = np.c_[K, np.zeros(3)].ravel()
        kw = {"D": np.asarray(dist, np.float64), "K": K.ravel(), "R": np.eye(3).ravel(), "P": P} if self.ros1 else \
            {"d": np.asarray(dist, np.float64), "k": K.ravel(), "r": np.eye(3).ravel(), "p": P}
        return g["sensor_msgs/msg/CameraInfo"](header=self.header(t, "camera_optical_frame"), height=hw[0], width=hw[1],
                                               distortion_model="plumb_bob", binning_x=0, binning_y=0, roi=roi, **kw)

    def cloud(self, t: float, pts: np.ndarray, inten: np.ndarray, ring: np.ndarray, f64: bool, no_xyz: bool,
              no_ring: bool = False) -> object:
        g = self.T
        F = g["sensor_msgs/msg/PointField"]
        ft = "<f8" if f64 else "<f4"
        # intensity first, then z, x, y, a pad byte pair, ring last: any order must work
        dt = np.dtype({"names": ["intensity", "z", "x", "y", "ring"], "formats": ["<f4", ft, ft, ft, "<u2"],
                       "offsets": [0, 4, 4 + np.dtype(ft).itemsize, 4 + 2 * np.dtype(ft).itemsize,
                                   4 + 3 * np.dtype(ft).itemsize + 2], "itemsize": 4 + 3 * np.dtype(ft).itemsize + 6})
        rec = np.zeros(len(pts), dt)
        rec["x"], rec["y"], rec["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
        rec["intensity"], rec["ring"] = inten.astype(np.float32), ring
        code = 8 if f64 else 7
        fields = [F(name="intensity", offset=0, datatype=7, count=1)]
        names = ("zz", "xx", "yy") if no_xyz else ("z", "x", "y")
        fields += [F(name=n, offset=dt.fields[k][1], datatype=code, count=1) for n, k in zip(names, ("z", "x", "y"))]
        if not no_ring:  # else its two bytes are padding
            fields.append(F(name="ring", offset=dt.fields["ring"][1], datatype=4, count=1))
        return g["sensor_msgs/msg/PointCloud2"](header=self.header(t, "velodyne"), height=1, width=len(pts),
                                                fields=fields, is_bigendian=False, point_step=dt.itemsize,
                                                row_step=dt.itemsize * len(pts),
                                                data=np.frombuffer(rec.tobytes(), np.uint8), is_dense=True)

    def compressed(self, t: float, jpeg: bytes) -> object:
        return self.T["sensor_msgs/msg/CompressedImage"](header=self.header(t, "camera_optical_frame"), format="jpeg",
                                                          data=np.frombuffer(jpeg, np.uint8))

    def raw(self, t: float, rgb: np.ndarray, enc: str) -> object:
        img = {"rgb8": rgb, "bgr8": rgb[:, :, ::-1], "mono8": rgb[:, :, :1]}[enc]
        h, w, c = img.shape
        return self.T["sensor_msgs/msg/Image"](header=self.header(t, "camera_optical_frame"), height=h, width=w,
                                                encoding=enc, is_bigendian=0, step=w * c,
                                                data=np.ascontiguousarray(img).reshape(-1))

    def odometry(self, t: float, xyz_yaw: np.ndarray) -> object:
        g = self.T
        q = _quat(T_world_vehicle(*xyz_yaw)[:3, :3])
        pose = g["geometry_msgs/msg/Pose"](position=g["geometry_msgs/msg/Point"](x=xyz_yaw[0], y=xyz_yaw[1], z=xyz_yaw[2]),
                                           orientation=g["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]))
        zero3 = g["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
        twist = g["geometry_msgs/msg/Twist"](linear=zero3, angular=zero3)
        return g["nav_msgs/msg/Odometry"](
            header=self.header(t, "map"), child_frame_id="base_link",
            pose=g["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
            twist=g["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)))

    def fix(self, t: float, lat: float, lon: float, status: int = 0) -> object:
        g = self.T
        st = g["sensor_msgs/msg/NavSatStatus"](status=status, service=1)
        return g["sensor_msgs/msg/NavSatFix"](header=self.header(t, "gps"), status=st, latitude=lat, longitude=lon,
                                              altitude=0.0, position_covariance=np.zeros(9),
                                              position_covariance_type=0)


class _BagOut:
    """One writer over the three containers, with topics registered on first use."""

    def __init__(self, path: Path, fmt: str, msgs: _Msgs) -> None:
        self.msgs, self.conns = msgs, {}
        if fmt == "ros1":
            self.w = Writer1(path)
        else:
            plugin = StoragePlugin.SQLITE3 if fmt == "ros2-sqlite3" else StoragePlugin.MCAP
            self.w = Writer2(path, version=9, storage_plugin=plugin)
        self.w.open()

    def write(self, topic: str, msgtype: str, t: float, msg: object) -> None:
        if topic not in self.conns:
            self.conns[topic] = self.w.add_connection(topic, msgtype, typestore=self.msgs.ts)
        self.w.write(self.conns[topic], int(round(t * 1e9)), self.msgs.ser(msg, msgtype))

    def close(self) -> None:
        self.w.close()


def _events(session: Session, spec: BagSpec, m: _Msgs) -> list[tuple[float, int, str, str, object]]:
    """Every message as (bag time, order, topic, type, message), sorted by time."""
    cal = session.manifest.calibration
    T_laser_vehicle = invert_T(cal.T_vehicle_laser)
    t0 = float(session.frame_stamp_s[0])
    ev: list = []
    if spec.spoil != "no_tf_static":
        st = [m.transform(t0, "base_link", "camera_optical_frame", cal.T_vehicle_camera),
              m.transform(t0, "base_link", "velodyne", cal.T_vehicle_laser)]
        ev.append((t0 - 0.5, 0, "/tf_static", "tf2_msgs/msg/TFMessage", m.tf(st)))
    ev.append((t0 - 0.5, 1, INFO, "sensor_msgs/msg/CameraInfo", m.camera_info(t0, cal.K, cal.dist, cal.image_hw)))
    for i, t in enumerate(session.frame_stamp_s):
        t = float(t)
        if spec.spoil == "unsorted" and i == 5:
            t = float(session.frame_stamp_s[3])  # the stamp goes back: a clock jump
        sc = session.laser(i)
        pts = sc.points_vehicle_m.astype(np.float64) @ T_laser_vehicle[:3, :3].T + T_laser_vehicle[:3, 3]
        ev.append((t, 3, LASER, "sensor_msgs/msg/PointCloud2",
                   m.cloud(t, pts, sc.intensity, sc.ring, spec.float64, spec.spoil == "no_xyz", spec.no_ring)))
        if spec.raw_image:
            ev.append((t, 4, CAM.rsplit("/", 1)[0], "sensor_msgs/msg/Image", m.raw(t, session.image(i), spec.raw_image)))
        else:
            ev.append((t, 4, CAM, "sensor_msgs/msg/CompressedImage", m.compressed(t, session.image_jpeg(i))))
        if spec.spoil == "two_cameras":
            ev.append((t, 5, "/camera2/image/compressed", "sensor_msgs/msg/CompressedImage",
                       m.compressed(t, session.image_jpeg(i))))
    if spec.spoil == "no_camera":
        ev = [e for e in ev if "image" not in e[2]]
    ev += _pose_events(session, spec, m)
    for k, (t, ll) in enumerate(zip(session.gps_stamp_s, session.gps_lat_lon)):
        lat = float("nan") if spec.spoil == "nan_fix" and k == 2 else float(ll[0])
        ev.append((float(t), 2, GPS, "sensor_msgs/msg/NavSatFix", m.fix(float(t), lat, float(ll[1]))))
    return sorted(ev, key=lambda e: (e[0], e[1]))


def _pose_events(session: Session, spec: BagSpec, m: _Msgs) -> list:
    from navviz.maps.geodesy import LocalFrame

    ev = []
    frame = LocalFrame(*session.manifest.georef.origin_lat_lon)
    T_map_odom = T_world_vehicle(3.0, -2.0, 0.0, 0.3)  # a non-trivial map -> odom for the tf chain
    for k, (t, p) in enumerate(zip(session.pose_stamp_s, session.poses_xyz_yaw)):
        t = float(t)
        if spec.spoil == "pose_gap" and 8 <= k < 14:
            continue
        if spec.pose_via_tf:
            T_odom_base = invert_T(T_map_odom) @ T_world_vehicle(*p)
            tfs = [m.transform(t, "odom", "base_link", T_odom_base)]
            if k % 5 == 0:
                tfs.append(m.transform(t, "map", "odom", T_map_odom))
            ev.append((t, 1, "/tf", "tf2_msgs/msg/TFMessage", m.tf(tfs)))
        else:
            ev.append((t, 1, ODOM, "nav_msgs/msg/Odometry", m.odometry(t, np.asarray(p, np.float64))))
        if spec.rtk:
            ll = frame.to_lat_lon(np.asarray(p[:2])[None])[0]
            ev.append((t, 2, RTK, "sensor_msgs/msg/NavSatFix", m.fix(t, float(ll[0]), float(ll[1]))))
    return ev


def write_bag(session_folder: Path, out: Path, spec: BagSpec = BagSpec()) -> Path:
    """Write ``session_folder`` as a bag at ``out``; returns the path to import (the .mcap file for "mcap")."""
    session = Session.open(session_folder)
    m = _Msgs(spec.fmt == "ros1")
    path = out.with_suffix(".bag") if spec.fmt == "ros1" else out
    bag = _BagOut(path, "ros2-mcap" if spec.fmt == "mcap" else spec.fmt, m)
    try:
        for t, _, topic, msgtype, msg in _events(session, spec, m):
            bag.write(topic, msgtype, t, msg)
    finally:
        bag.close()
    if spec.fmt == "mcap":
        return next(path.glob("*.mcap"))
    return path
