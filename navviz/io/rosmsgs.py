"""ROS messages (as rosbags deserialises them) -> numpy: images, PointCloud2, CameraInfo, tf, fixes.

Field names follow the message definitions; ROS 1 spells CameraInfo's matrices ``K``/``D``,
ROS 2 ``k``/``d``: both are read. Every decoder raises ``ValueError`` with the problem; the
importer adds the file and topic.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

# sensor_msgs/PointField datatypes -> numpy scalar types (the byte order is added per message)
POINTFIELD_DTYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
_BAYER = {"bayer_rggb8": cv2.COLOR_BayerBG2RGB, "bayer_bggr8": cv2.COLOR_BayerRG2RGB,
          "bayer_gbrg8": cv2.COLOR_BayerGR2RGB, "bayer_grbg8": cv2.COLOR_BayerGB2RGB}


def stamp_s(msg: object) -> float:
    """The header stamp of a message, seconds (ROS 1 and ROS 2 both as sec + nanosec here)."""
    st = msg.header.stamp
    return float(st.sec) + 1e-9 * float(st.nanosec)


@dataclass(frozen=True)
class DecodedImage:
    """A camera message: ``jpeg`` bytes kept as they are when the source is JPEG (no re-encode),
    else ``rgb: (H, W, 3) uint8``; ``image_hw`` either way."""

    image_hw: tuple[int, int]
    jpeg: bytes | None = None
    rgb: np.ndarray | None = None


def jpeg_size(data: bytes) -> tuple[int, int] | None:
    """(H, W) from a JPEG's start-of-frame marker without decoding it; None if not a JPEG."""
    if len(data) < 4 or data[:2] != b"\xff\xd8":
        return None
    i = 2
    while i + 9 < len(data):
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:
            i += 2
            continue
        seg = int.from_bytes(data[i + 2:i + 4], "big")
        if marker in (0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF):
            return int.from_bytes(data[i + 5:i + 7], "big"), int.from_bytes(data[i + 7:i + 9], "big")
        i += 2 + seg
    return None


def decode_compressed(msg: object) -> DecodedImage:
    """sensor_msgs/CompressedImage: JPEG passes through, PNG (or anything cv2 reads) is decoded."""
    data = bytes(msg.data)
    hw = jpeg_size(data)
    if hw is not None and data[-2:] == b"\xff\xd9":
        return DecodedImage(hw, jpeg=data)
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if img is None:
        raise ValueError(f"compressed image (format {msg.format!r}) does not decode")
    return DecodedImage(img.shape[:2], rgb=img[:, :, ::-1].copy())


def decode_raw(msg: object) -> DecodedImage:
    """sensor_msgs/Image in rgb8, bgr8, mono8, bgra8/rgba8 or bayer_*8 to RGB."""
    h, w, enc, step = int(msg.height), int(msg.width), str(msg.encoding).lower(), int(msg.step)
    ch = {"rgb8": 3, "bgr8": 3, "mono8": 1, "8uc1": 1, "8uc3": 3, "rgba8": 4, "bgra8": 4, **dict.fromkeys(_BAYER, 1)}
    if enc not in ch:
        raise ValueError(f"image encoding {msg.encoding!r} is not supported (rgb8, bgr8, mono8, rgba8, bgra8, bayer_*8)")
    buf = np.frombuffer(bytes(msg.data), np.uint8)
    if step < w * ch[enc] or len(buf) < step * h:
        raise ValueError(f"image data has {len(buf)} bytes, expected {h} rows of {step} (>= {w * ch[enc]})")
    img = buf[: step * h].reshape(h, step)[:, : w * ch[enc]].reshape(h, w, ch[enc])
    if enc in _BAYER:
        rgb = cv2.cvtColor(img[:, :, 0], _BAYER[enc])
    elif ch[enc] == 1:
        rgb = np.repeat(img, 3, axis=2)
    elif enc in ("bgr8", "8uc3", "bgra8"):
        rgb = img[:, :, 2::-1]
    else:
        rgb = img[:, :, :3]
    return DecodedImage((h, w), rgb=np.ascontiguousarray(rgb))


@dataclass(frozen=True)
class CloudArrays:
    """A PointCloud2 in its own frame: ``points_m (M, 3) float32`` (finite rows only),
    ``intensity (M,) uint8`` (0 if absent), ``ring (M,) uint8`` or None when the cloud has none."""

    points_m: np.ndarray
    intensity: np.ndarray
    ring: np.ndarray | None


def cloud_dtype(msg: object) -> np.dtype:
    """The numpy record type of one point of a PointCloud2 (any field order, padding kept)."""
    order = ">" if msg.is_bigendian else "<"
    names, formats, offsets = [], [], []
    for f in msg.fields:
        if f.datatype not in POINTFIELD_DTYPES:
            raise ValueError(f"field {f.name!r} has unknown datatype {f.datatype}")
        if int(f.count) != 1 or f.name in names:
            continue
        names.append(f.name)
        formats.append(order + POINTFIELD_DTYPES[f.datatype])
        offsets.append(int(f.offset))
    return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": int(msg.point_step)})


def decode_cloud(msg: object) -> CloudArrays:
    """sensor_msgs/PointCloud2 with x, y, z (float32 or float64), optional intensity and ring."""
    dt = cloud_dtype(msg)
    missing = [k for k in ("x", "y", "z") if k not in dt.names]
    if missing:
        raise ValueError(f"PointCloud2 has no field {', '.join(missing)} (fields: {', '.join(dt.names) or 'none'})")
    h, w, row, step = int(msg.height), int(msg.width), int(msg.row_step), int(msg.point_step)
    n = h * w
    buf = np.frombuffer(msg.data, np.uint8)
    if step <= 0 or len(buf) < (h - 1) * row + w * step:
        raise ValueError(f"PointCloud2 data has {len(buf)} bytes, too few for {n} points of {step} bytes")
    if h > 1 and row != w * step:  # padded rows: drop the padding
        buf = np.ascontiguousarray(buf[: h * row].reshape(h, row)[:, : w * step]).reshape(-1)
    rec = np.frombuffer(buf[: n * step], dt, count=n)
    xyz = np.stack([rec["x"], rec["y"], rec["z"]], 1).astype(np.float32)
    keep = np.isfinite(xyz).all(1)
    inten = np.zeros(n, np.uint8)
    if "intensity" in dt.names:
        v = rec["intensity"].astype(np.float32)
        scale = 255.0 if v.dtype.kind == "f" and n and np.nanmax(v, initial=0) <= 1.0 else 1.0
        inten = np.clip(np.nan_to_num(v * scale), 0, 255).astype(np.uint8)
    ring = np.clip(rec["ring"], 0, 255).astype(np.uint8)[keep] if "ring" in dt.names else None
    return CloudArrays(xyz[keep], inten[keep], ring)


def camera_info(msg: object) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
    """sensor_msgs/CameraInfo -> ``K (3, 3)``, ``dist (5,)`` OpenCV k1 k2 p1 p2 k3, ``(H, W)``."""
    k = np.asarray(getattr(msg, "k", None) if hasattr(msg, "k") else msg.K, np.float64)
    d = np.asarray(getattr(msg, "d", None) if hasattr(msg, "d") else msg.D, np.float64).reshape(-1)
    if k.size != 9 or not np.isfinite(k).all() or k[0] <= 0 or k[4] <= 0:
        raise ValueError(f"camera_info K is not a pinhole matrix: {k.tolist()}")
    model = str(msg.distortion_model)
    if model not in ("", "plumb_bob", "rational_polynomial") and np.any(d != 0):
        raise ValueError(f"camera_info distortion model {model!r} is not supported (plumb_bob)")
    dist = np.zeros(5)
    dist[: min(5, d.size)] = d[:5]
    return k.reshape(3, 3), dist, (int(msg.height), int(msg.width))


def quat_to_R(x: float, y: float, z: float, w: float) -> np.ndarray:
    """(3, 3) rotation of a unit quaternion (x, y, z, w); normalised first."""
    q = np.array([x, y, z, w], np.float64)
    n = np.linalg.norm(q)
    if not np.isfinite(n) or n < 1e-9:
        raise ValueError(f"quaternion {q.tolist()} is not a rotation")
    x, y, z, w = q / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def transform_T(tf: object) -> np.ndarray:
    """geometry_msgs/Transform -> (4, 4) T_parent_child."""
    r, t = tf.rotation, tf.translation
    T = np.eye(4)
    T[:3, :3] = quat_to_R(r.x, r.y, r.z, r.w)
    T[:3, 3] = (t.x, t.y, t.z)
    return T


def pose_T(pose: object) -> np.ndarray:
    """geometry_msgs/Pose -> (4, 4) T_frame_child."""
    o, p = pose.orientation, pose.position
    T = np.eye(4)
    T[:3, :3] = quat_to_R(o.x, o.y, o.z, o.w)
    T[:3, 3] = (p.x, p.y, p.z)
    return T


def T_to_xyz_yaw(T: np.ndarray) -> np.ndarray:
    """(4, 4) pose -> (x, y, z, yaw): yaw of the body x axis in the parent's x-y plane."""
    return np.array([T[0, 3], T[1, 3], T[2, 3], np.arctan2(T[1, 0], T[0, 0])])
