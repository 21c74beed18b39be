"""In-place readers of the two big ROS 1 messages (CompressedImage, PointCloud2).

rosbags' generic deserialiser builds every field and copies the payload; for the camera and
laser streams, which are most of a bag's bytes, the importer reads the serialised ROS 1 record
in place instead and hands ``rosmsgs``' decoders an object with the same field names, its
``data`` a zero-copy view. The caller checks the first message of a topic against rosbags'
deserialiser and uses these only when they agree (``agrees``).
"""

from __future__ import annotations

import struct
from types import SimpleNamespace

import numpy as np

from navviz.io.rosmsgs import RosMsg

_U32 = struct.Struct("<I")


def _header(mv: memoryview) -> tuple[SimpleNamespace, int]:
    sec, nsec = _U32.unpack_from(mv, 4)[0], _U32.unpack_from(mv, 8)[0]
    n = _U32.unpack_from(mv, 12)[0]
    frame_id = bytes(mv[16:16 + n]).decode()
    stamp = SimpleNamespace(sec=sec, nanosec=nsec)
    return SimpleNamespace(stamp=stamp, frame_id=frame_id), 16 + n


def _string(mv: memoryview, p: int) -> tuple[str, int]:
    n = _U32.unpack_from(mv, p)[0]
    return bytes(mv[p + 4:p + 4 + n]).decode(), p + 4 + n


def _blob(mv: memoryview, p: int) -> tuple[np.ndarray, int]:
    n = _U32.unpack_from(mv, p)[0]
    if p + 4 + n > len(mv):
        raise ValueError(f"message data claims {n} bytes, {len(mv) - p - 4} left")
    return np.frombuffer(mv, np.uint8, n, p + 4), p + 4 + n


def compressed_image(raw: bytes | memoryview) -> RosMsg:
    """sensor_msgs/CompressedImage (ROS 1): header, format, data."""
    mv = memoryview(raw)
    header, p = _header(mv)
    fmt, p = _string(mv, p)
    data, _ = _blob(mv, p)
    return SimpleNamespace(header=header, format=fmt, data=data)


def point_cloud2(raw: bytes | memoryview) -> RosMsg:
    """sensor_msgs/PointCloud2 (ROS 1): header, size, fields, layout, data."""
    mv = memoryview(raw)
    header, p = _header(mv)
    height, width, nf = struct.unpack_from("<III", mv, p)
    p += 12
    fields = []
    for _ in range(nf):
        name, p = _string(mv, p)
        offset, datatype, count = struct.unpack_from("<IBI", mv, p)
        p += 9
        fields.append(SimpleNamespace(name=name, offset=offset, datatype=datatype, count=count))
    is_big = bool(mv[p])
    point_step, row_step = struct.unpack_from("<II", mv, p + 1)
    data, p = _blob(mv, p + 9)
    return SimpleNamespace(header=header, height=height, width=width, fields=fields, is_bigendian=is_big,
                           point_step=point_step, row_step=row_step, data=data, is_dense=bool(mv[p]))


READERS = {"sensor_msgs/msg/CompressedImage": compressed_image, "sensor_msgs/msg/PointCloud2": point_cloud2}


def agrees(fast: RosMsg, full: RosMsg) -> bool:
    """Whether an in-place message equals rosbags' deserialisation of the same bytes."""
    if (fast.header.stamp.sec, fast.header.stamp.nanosec, fast.header.frame_id) != (
            full.header.stamp.sec, full.header.stamp.nanosec, full.header.frame_id):
        return False
    if not np.array_equal(np.asarray(fast.data), np.asarray(full.data)):
        return False
    if hasattr(full, "format"):
        return bool(fast.format == full.format)
    same = [(f.name, f.offset, f.datatype, f.count) for f in fast.fields] == [
        (f.name, f.offset, f.datatype, f.count) for f in full.fields]
    return same and all(getattr(fast, k) == getattr(full, k) for k in (
        "height", "width", "is_bigendian", "point_step", "row_step", "is_dense"))
