"""The in-place ROS 1 readers against rosbags' own ROS 1 serialiser and deserialiser."""

from __future__ import annotations

import numpy as np
from rosbags.typesys import Stores, get_typestore

from navviz.io import ros1fast
from navviz.io.rosmsgs import decode_cloud

TS = get_typestore(Stores.ROS1_NOETIC)
T = TS.types


def _header(frame: str):
    return T["std_msgs/msg/Header"](seq=7, stamp=T["builtin_interfaces/msg/Time"](sec=1700000000, nanosec=123456789),
                                    frame_id=frame)


def test_point_cloud2_in_place_equals_rosbags():
    rng = np.random.default_rng(3)
    dt = np.dtype({"names": ["x", "y", "z", "intensity", "ring"], "formats": ["<f4", "<f4", "<f4", "<f4", "<u2"],
                   "offsets": [0, 4, 8, 12, 16], "itemsize": 22})
    rec = np.zeros(50, dt)
    rec["x"], rec["y"], rec["z"] = rng.normal(0, 10, (3, 50)).astype(np.float32)
    rec["intensity"], rec["ring"] = rng.uniform(0, 90, 50), rng.integers(0, 32, 50)
    F = T["sensor_msgs/msg/PointField"]
    fields = [F(name=n, offset=o, datatype=d, count=1) for n, o, d in
              (("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("intensity", 12, 7), ("ring", 16, 4))]
    msg = T["sensor_msgs/msg/PointCloud2"](header=_header("velodyne"), height=1, width=50, fields=fields,
                                           is_bigendian=False, point_step=22, row_step=22 * 50,
                                           data=np.frombuffer(rec.tobytes(), np.uint8), is_dense=True)
    raw = TS.serialize_ros1(msg, "sensor_msgs/msg/PointCloud2")
    fast, full = ros1fast.point_cloud2(raw), TS.deserialize_ros1(raw, "sensor_msgs/msg/PointCloud2")
    assert ros1fast.agrees(fast, full)
    a, b = decode_cloud(fast), decode_cloud(full)
    np.testing.assert_array_equal(a.points_m, b.points_m)
    np.testing.assert_array_equal(a.ring, rec["ring"].astype(np.uint8))
    np.testing.assert_array_equal(a.points_m[:, 0], rec["x"])


def test_compressed_image_in_place_and_a_disagreement_is_seen():
    data = np.arange(300, dtype=np.uint8)
    msg = T["sensor_msgs/msg/CompressedImage"](header=_header("cam_optical"), format="jpeg", data=data)
    raw = TS.serialize_ros1(msg, "sensor_msgs/msg/CompressedImage")
    fast, full = ros1fast.compressed_image(raw), TS.deserialize_ros1(raw, "sensor_msgs/msg/CompressedImage")
    assert ros1fast.agrees(fast, full)
    assert fast.header.frame_id == "cam_optical" and fast.header.stamp.nanosec == 123456789
    np.testing.assert_array_equal(fast.data, data)
    other = T["sensor_msgs/msg/CompressedImage"](header=_header("cam_optical"), format="png", data=data)
    assert not ros1fast.agrees(fast, other)
