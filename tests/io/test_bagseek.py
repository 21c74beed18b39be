"""The in-place ROS 1 readers yield what rosbags' own reader yields, message for message.

``chunk_messages`` (camera / laser: whole chunks, zero-copy views) and ``small_messages``
(light topics: one record at a time) walk the bag's index themselves; the oracle is
``AnyReader.messages`` on the same bag, written by rosbags' writer with many small chunks,
plain and compressed, with two connections whose messages interleave out of time order within
the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from navviz.io.bagseek import chunk_messages, small_messages

TS = get_typestore(Stores.ROS1_NOETIC)


def _bag(path: Path, compression: str | None) -> Path:
    g, rng = TS.types, np.random.default_rng(5)
    w = Writer(path)
    if compression:
        w.set_compression(getattr(Writer.CompressionFormat, compression))
    w.chunk_threshold = 4000  # many chunks, a few messages each
    with w:
        big = w.add_connection("/big", "sensor_msgs/msg/CompressedImage", typestore=TS)
        small = w.add_connection("/small", "std_msgs/msg/String", typestore=TS)
        for k in range(60):
            t = 1_700_000_000_000_000_000 + k * 50_000_000
            hdr = g["std_msgs/msg/Header"](seq=k, stamp=g["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9),
                                           frame_id="cam")
            data = rng.integers(0, 255, int(rng.integers(10, 1500)), dtype=np.uint8)
            w.write(big, t, TS.serialize_ros1(g["sensor_msgs/msg/CompressedImage"](header=hdr, format="jpeg", data=data),
                                              "sensor_msgs/msg/CompressedImage"))
            for j in range(3):  # written after the big message but stamped before it
                w.write(small, t - 20_000_000 + j, TS.serialize_ros1(g["std_msgs/msg/String"](data=f"m{k}.{j}" * (k % 7)),
                                                                     "std_msgs/msg/String"))
    return path


@pytest.mark.parametrize("compression", [None, "LZ4", "BZ2"])
def test_in_place_readers_match_rosbags(tmp_path, compression):
    bag = _bag(tmp_path / "x.bag", compression)
    with AnyReader([bag]) as r:
        assert len(r.readers[0].chunks) > 10
        for topics in (["/big"], ["/small"], ["/big", "/small"]):
            conns = [c for c in r.connections if c.topic in topics]
            want = [(c.topic, t, bytes(raw)) for c, t, raw in r.messages(connections=conns)]
            for read in (chunk_messages, small_messages):
                got = [(c.topic, t, bytes(raw)) for c, t, raw in read(r, conns)]
                assert got == want, (read.__name__, topics)


def test_chunk_views_stay_valid_after_the_next_chunk(tmp_path):
    bag = _bag(tmp_path / "x.bag", None)
    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic == "/big"]
        views = list(chunk_messages(r, conns))  # every view kept while later chunks are read
        want = [bytes(raw) for _, _, raw in r.messages(connections=conns)]
    assert [bytes(v) for _, _, v in views] == want


def test_a_cut_bag_raises_rather_than_yields_garbage(tmp_path):
    bag = _bag(tmp_path / "x.bag", None)
    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic == "/big"]
        chunk = r.readers[0].chunks[max(r.readers[0].chunks)]
        with open(bag, "r+b") as f:
            f.truncate(chunk.datapos + 10)  # the index is already read: the last chunk is cut short
        with pytest.raises((EOFError, OSError, ValueError)):
            list(chunk_messages(r, conns))
