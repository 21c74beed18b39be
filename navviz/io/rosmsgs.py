"""ROS messages (as rosbags deserialises them) -> numpy: images, PointCloud2, CameraInfo, tf, fixes.

Field names follow the message definitions; ROS 1 spells CameraInfo's matrices ``K``/``D``,
ROS 2 ``k``/``d``: both are read. Every decoder raises ``ValueError`` with the problem; the
importer adds the file and topic.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

# A message as rosbags deserialises it: a generated dataclass per type, its fields read by name.
RosMsg = Any

# sensor_msgs/PointField datatypes -> numpy scalar types (the byte order is added per message)
POINTFIELD_DTYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
_BAYER = {"bayer_rggb8": cv2.COLOR_BayerBG2RGB, "bayer_bggr8": cv2.COLOR_BayerRG2RGB,
          "bayer_gbrg8": cv2.COLOR_BayerGR2RGB, "bayer_grbg8": cv2.COLOR_BayerGB2RGB}


def stamp_s(msg: RosMsg) -> float:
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


def decode_compressed(msg: RosMsg) -> DecodedImage:
    """sensor_msgs/CompressedImage: JPEG passes through, PNG (or anything cv2 reads) is decoded."""
    data = bytes(msg.data)
    hw = jpeg_size(data)
    if hw is not None and data[-2:] == b"\xff\xd9":
        return DecodedImage(hw, jpeg=data)
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if img is None:
        raise ValueError(f"compressed image (format {msg.format!r}) does not decode")
    return DecodedImage(img.shape[:2], rgb=img[:, :, ::-1].copy())


def decode_raw(msg: RosMsg) -> DecodedImage:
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


def cloud_fields(msg: RosMsg) -> dict[str, tuple[int, np.dtype]]:
    """name -> (byte offset, numpy dtype) of the scalar fields of a PointCloud2 (any order, padding ok)."""
    order = ">" if msg.is_bigendian else "<"
    out: dict[str, tuple[int, np.dtype]] = {}
    for f in msg.fields:
        if f.datatype not in POINTFIELD_DTYPES:
            raise ValueError(f"field {f.name!r} has unknown datatype {f.datatype}")
        if int(f.count) == 1 and f.name not in out:
            out[f.name] = (int(f.offset), np.dtype(order + POINTFIELD_DTYPES[f.datatype]))
    return out


def cloud_layout(msg: RosMsg) -> dict[str, tuple[int, np.dtype]]:
    """``cloud_fields`` of a PointCloud2 that has x, y and z (else ``ValueError``)."""
    fields = cloud_fields(msg)
    missing = [k for k in ("x", "y", "z") if k not in fields]
    if missing:
        raise ValueError(f"PointCloud2 has no field {', '.join(missing)} (fields: {', '.join(fields) or 'none'})")
    return fields


def decode_cloud(msg: RosMsg) -> CloudArrays:
    """sensor_msgs/PointCloud2 with x, y, z (float32 or float64), optional intensity and ring.

    Each field is read as a strided view into the message bytes (no per-point records), which
    keeps a 30k-point cloud well under a millisecond."""
    fields = cloud_layout(msg)
    h, w, row, step = int(msg.height), int(msg.width), int(msg.row_step), int(msg.point_step)
    n = h * w
    buf = np.frombuffer(msg.data, np.uint8)
    if step <= 0 or len(buf) < (h - 1) * row + w * step:
        raise ValueError(f"PointCloud2 data has {len(buf)} bytes, too few for {n} points of {step} bytes")
    if h > 1 and row != w * step:  # padded rows: drop the padding
        buf = np.ascontiguousarray(buf[: h * row].reshape(h, row)[:, : w * step]).reshape(-1)
    for name, (off, dt) in fields.items():
        if off + dt.itemsize > step:
            raise ValueError(f"field {name!r} at offset {off} does not fit a point of {step} bytes")

    def col(name: str) -> np.ndarray:
        off, dt = fields[name]
        return np.ndarray((n,), dt, buffer=buf, offset=off, strides=(step,))

    # one 1-D strided copy per column: numpy copies those ~20x faster than an (n, 3) strided view
    xyz = np.stack([col(name).astype(np.float32) for name in ("x", "y", "z")], 1)
    inten = np.zeros(n, np.uint8)
    if "intensity" in fields:
        v = col("intensity").astype(np.float32)
        top = v.max() if n else 0.0
        if not np.isfinite(top) and n:
            top = np.nanmax(v)
        if n and top <= 1.0:
            v *= 255.0  # reflectance in [0, 1]
        np.clip(v, 0, 255, out=v)
        inten = v.astype(np.uint8)
    ring = None
    if "ring" in fields:
        r = col("ring")
        ring = r.astype(np.uint8) if r.dtype.itemsize == 1 else np.minimum(r, 255).astype(np.uint8)
    if np.isfinite(xyz.sum()):  # one reduction: the usual case of a cloud without invalid points
        return CloudArrays(xyz, inten, ring)
    keep = np.isfinite(xyz).all(1)
    return CloudArrays(xyz[keep], inten[keep], None if ring is None else ring[keep])


def camera_info(msg: RosMsg) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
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


def transform_T(tf: RosMsg) -> np.ndarray:
    """geometry_msgs/Transform -> (4, 4) T_parent_child."""
    r, t = tf.rotation, tf.translation
    T = np.eye(4)
    T[:3, :3] = quat_to_R(r.x, r.y, r.z, r.w)
    T[:3, 3] = (t.x, t.y, t.z)
    return T


def pose_T(pose: RosMsg) -> np.ndarray:
    """geometry_msgs/Pose -> (4, 4) T_frame_child."""
    o, p = pose.orientation, pose.position
    T = np.eye(4)
    T[:3, :3] = quat_to_R(o.x, o.y, o.z, o.w)
    T[:3, 3] = (p.x, p.y, p.z)
    return T


def _string_end(raw: memoryview, pos: int, align: bool) -> int:
    """Position after a serialised string at ``pos`` (CDR: 4-aligned length incl. NUL)."""
    if align:
        pos = (pos + 3) & ~3
    return pos + 4 + int.from_bytes(raw[pos:pos + 4], "little")


def odometry_fast(raw: bytes | memoryview, cdr: bool) -> tuple[float, np.ndarray] | None:
    """(stamp_s, pose (7,) x y z qx qy qz qw) of a serialised nav_msgs/Odometry, read in place.

    rosbags' generic deserialiser costs ~0.4 ms an Odometry; at 50-100 Hz that is most of an
    import's time. ROS 1 and little-endian CDR layouts only; None for anything else (the caller
    then deserialises as usual and checks this reader against it on the first message)."""
    mv = memoryview(raw)
    if cdr:
        if len(mv) < 8 or mv[1] != 1:  # encapsulation: CDR little endian
            return None
        body = mv[4:]
        sec, nsec = int.from_bytes(body[0:4], "little", signed=True), int.from_bytes(body[4:8], "little")
        p = _string_end(body, 8, True)
        p = _string_end(body, p, True)
        p = (p + 7) & ~7
    else:
        body = mv
        sec, nsec = int.from_bytes(body[4:8], "little"), int.from_bytes(body[8:12], "little")
        p = _string_end(body, 12, False)
        p = _string_end(body, p, False)
    if p + 56 > len(body):
        return None
    return sec + 1e-9 * nsec, np.frombuffer(body[p:p + 56], "<f8").copy()


def T_to_xyz_yaw(T: np.ndarray) -> np.ndarray:
    """(4, 4) pose -> (x, y, z, yaw): yaw of the body x axis in the parent's x-y plane."""
    return np.array([T[0, 3], T[1, 3], T[2, 3], np.arctan2(T[1, 0], T[0, 0])])
