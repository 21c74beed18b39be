"""Reading a few small topics of a ROS 1 bag without reading the chunks they share with images.

rosbags' ROS 1 reader loads a whole chunk to yield one message from it; a bag's poses, tf and
fixes are spread over every chunk, next to the images and clouds, so reading them that way
reads the whole bag. For an uncompressed chunk the bag's index gives each message's offset, so
``small_messages`` seeks to it and reads that record alone (a few hundred bytes instead of a
chunk of megabytes). Compressed chunks, ROS 2 and MCAP go through ``AnyReader.messages``.
"""

from __future__ import annotations

import heapq
import io
import os
from collections.abc import Collection, Iterator

from rosbags.highlevel import AnyReader
from rosbags.interfaces import Connection
from rosbags.rosbag1 import Reader as Reader1
from rosbags.rosbag1.reader import Header, RecordType, decompressors, read_bytes, read_uint32

_PLAIN = decompressors["none"]


def _seekable_ros1(reader: AnyReader) -> Reader1 | None:
    """The single ROS 1 reader of ``reader`` when all its chunks are uncompressed, else None."""
    if len(reader.readers) != 1 or not isinstance(reader.readers[0], Reader1):
        return None
    r1 = reader.readers[0]
    if r1.bio is None or any(ch.decompressor is not _PLAIN for ch in r1.chunks.values()):
        return None
    return r1


def small_messages(reader: AnyReader, conns: Collection[Connection]) -> Iterator[tuple[Connection, int, bytes]]:
    """``(connection, time_ns, raw)`` of ``conns`` in time order, like ``AnyReader.messages``."""
    r1 = _seekable_ros1(reader)
    if r1 is None:
        yield from reader.messages(connections=conns)
        return
    bio = r1.bio
    assert bio is not None
    by_id = {c.id: c for c in conns}
    for entry in heapq.merge(*(r1.indexes[i] for i in by_id)):
        bio.seek(r1.chunks[entry.chunk_pos].datapos + entry.offset)
        while True:  # connection records may precede the message record
            header = Header.read(bio)
            op = header.get_uint8("op")
            if op != RecordType.CONNECTION:
                break
            bio.seek(read_uint32(bio), os.SEEK_CUR)
        if op != RecordType.MSGDATA:
            raise io.UnsupportedOperation("expected message data at an index entry")
        data = read_bytes(bio, read_uint32(bio))
        yield by_id[header.get_uint32("conn")], entry.time, data
