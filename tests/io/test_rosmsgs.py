"""Message decoders against messages built with rosbags' own types: PointCloud2 layouts
(padded rows, NaN points, big endian, float64, uint8 ring), images, JPEG size."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from navviz.io.rosmsgs import decode_cloud, decode_compressed, decode_raw, jpeg_size

T = get_typestore(Stores.ROS2_HUMBLE).types


def _header():
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=1, nanosec=0), frame_id="l")


def _cloud(rec: np.ndarray, fields, h: int, w: int, row_pad: int = 0, big: bool = False):
    F = T["sensor_msgs/msg/PointField"]
    step = rec.dtype.itemsize
    rows = rec.view(np.uint8).reshape(h, w * step)
    data = np.concatenate([rows, np.zeros((h, row_pad), np.uint8)], 1).reshape(-1)
    return T["sensor_msgs/msg/PointCloud2"](header=_header(), height=h, width=w,
                                            fields=[F(name=n, offset=o, datatype=d, count=1) for n, o, d in fields],
                                            is_bigendian=big, point_step=step, row_step=w * step + row_pad,
                                            data=data, is_dense=False)


@pytest.mark.parametrize("big", [False, True])
def test_organised_cloud_with_padding_nans_and_byte_order(big):
    e = ">" if big else "<"
    dt = np.dtype({"names": ["ring", "x", "y", "z", "intensity"], "formats": ["u1", e + "f8", e + "f8", e + "f8", e + "f4"],
                   "offsets": [0, 8, 16, 24, 32], "itemsize": 40})
    rng = np.random.default_rng(0)
    rec = np.zeros(12, dt)
    xyz = rng.normal(0, 10, (12, 3))
    xyz[[3, 7]] = np.nan  # invalid returns of an organised cloud
    rec["x"], rec["y"], rec["z"] = xyz.T
    rec["ring"], rec["intensity"] = np.arange(12), rng.uniform(0, 1, 12)
    msg = _cloud(rec, [("ring", 0, 2), ("x", 8, 8), ("y", 16, 8), ("z", 24, 8), ("intensity", 32, 7)], 3, 4,
                 row_pad=8, big=big)
    got = decode_cloud(msg)
    keep = np.isfinite(xyz).all(1)
    np.testing.assert_allclose(got.points_m, xyz[keep].astype(np.float32))
    np.testing.assert_array_equal(got.ring, np.arange(12)[keep])
    np.testing.assert_array_equal(got.intensity, (rec["intensity"][keep].astype(np.float32) * 255).astype(np.uint8))


def test_cloud_without_xyz_and_short_data():
    dt = np.dtype([("a", "<f4"), ("b", "<f4")])
    msg = _cloud(np.zeros(4, dt), [("a", 0, 7), ("b", 4, 7)], 1, 4)
    with pytest.raises(ValueError, match="no field x, y, z"):
        decode_cloud(msg)
    dt = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4")])
    msg = _cloud(np.zeros(4, dt), [("x", 0, 7), ("y", 4, 7), ("z", 8, 7)], 1, 4)
    msg.data = msg.data[:20]
    with pytest.raises(ValueError, match="too few"):
        decode_cloud(msg)


def test_images():
    rgb = np.random.default_rng(1).integers(0, 255, (6, 10, 3), np.uint8)
    for enc, arr in (("rgb8", rgb), ("bgr8", rgb[:, :, ::-1]), ("mono8", rgb[:, :, :1])):
        m = T["sensor_msgs/msg/Image"](header=_header(), height=6, width=10, encoding=enc, is_bigendian=0,
                                       step=10 * arr.shape[2] + 2,
                                       data=np.pad(np.ascontiguousarray(arr).reshape(6, -1), ((0, 0), (0, 2))).ravel())
        want = np.repeat(rgb[:, :, :1], 3, 2) if enc == "mono8" else rgb
        np.testing.assert_array_equal(decode_raw(m).rgb, want)
    bayer = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    m = T["sensor_msgs/msg/Image"](header=_header(), height=6, width=10, encoding="bayer_rggb8", is_bigendian=0,
                                   step=10, data=bayer.ravel())
    assert decode_raw(m).rgb.shape == (6, 10, 3)
    m.encoding = "yuv422"
    with pytest.raises(ValueError, match="not supported"):
        decode_raw(m)
    jpeg = cv2.imencode(".jpg", rgb)[1].tobytes()
    assert jpeg_size(jpeg) == (6, 10)
    c = T["sensor_msgs/msg/CompressedImage"](header=_header(), format="jpeg", data=np.frombuffer(jpeg, np.uint8))
    assert decode_compressed(c).jpeg == jpeg
    png = cv2.imencode(".png", rgb[:, :, ::-1])[1].tobytes()
    c.data, c.format = np.frombuffer(png, np.uint8), "png"
    np.testing.assert_array_equal(decode_compressed(c).rgb, rgb)
    c.data = np.frombuffer(b"garbage", np.uint8)
    with pytest.raises(ValueError, match="does not decode"):
        decode_compressed(c)
