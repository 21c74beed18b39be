"""Reading a ROS 1 bag's messages in place, in rosbags' order, without its per-message copies.

rosbags' ROS 1 reader copies every chunk twice (file -> bytes -> BytesIO), parses each record
header into a dict of strings and copies each message out again. For the two big streams
(camera and laser: most of a bag's bytes) ``chunk_messages`` reads each chunk once (a thread
reads a few chunks ahead) and yields zero-copy views of its message records; for the light streams
(poses, tf, fixes), spread over every chunk next to the images, ``small_messages`` reads each
indexed record alone with ``os.pread`` when the chunk is uncompressed (a few hundred bytes
instead of a chunk of megabytes). Both walk the bag's index merged by time, as
``AnyReader.messages`` does, so they yield the same messages in the same order; ROS 2 and MCAP
bags go through ``AnyReader.messages``.
"""

from __future__ import annotations

import contextlib
import heapq
import io
import os
import queue
import struct
import threading
from collections.abc import Collection, Generator, Iterator

from rosbags.highlevel import AnyReader
from rosbags.interfaces import Connection
from rosbags.rosbag1 import Reader as Reader1
from rosbags.rosbag1.reader import RecordType, decompressors

_PLAIN = decompressors["none"]
_U32 = struct.Struct("<I")
_SMALL_READ = 1024  # bytes read at a light message's offset; a longer record is read again whole


def _ros1(reader: AnyReader) -> Reader1 | None:
    """The single open ROS 1 reader of ``reader``, else None (ROS 2, MCAP, several bags)."""
    if len(reader.readers) != 1 or not isinstance(reader.readers[0], Reader1):
        return None
    r1 = reader.readers[0]
    return r1 if r1.bio is not None else None


def _record(buf: bytes, pos: int, limit: int) -> tuple[int, int, int, int]:
    """The record at ``pos`` of a chunk whose data ends at ``limit``: (op, connection id,
    data start, data length)."""
    end = pos + 4 + _U32.unpack_from(buf, pos)[0]
    p, op, conn = pos + 4, -1, -1
    while p < end:
        size = _U32.unpack_from(buf, p)[0]
        eq = buf.find(b"=", p + 4, p + 4 + size)
        if eq < 0:
            raise io.UnsupportedOperation("a record header field without '='")
        name = buf[p + 4:eq]
        if name == b"op":
            op = buf[eq + 1]
        elif name == b"conn":
            conn = _U32.unpack_from(buf, eq + 1)[0]
        p += 4 + size
    size = _U32.unpack_from(buf, end)[0] if end + 4 <= limit else -1
    if size < 0 or end + 4 + size > limit:
        raise io.UnsupportedOperation("a record runs past the end of its chunk")
    return op, conn, end + 4, size


def _message_at(buf: bytes, pos: int, limit: int) -> tuple[int, int, int]:
    """(connection id, data start, data length) of the message record at ``pos``, skipping the
    connection records that may precede it."""
    while True:
        op, conn, start, size = _record(buf, pos, limit)
        if op != RecordType.CONNECTION:
            break
        pos = start + size
    if op != RecordType.MSGDATA:
        raise io.UnsupportedOperation("expected message data at an index entry")
    return conn, start, size


def _chunks_ahead(r1: Reader1, order: list[int], ahead: int = 3) -> Generator[bytes, None, None]:
    """The data of the chunks at ``order``, read (and decompressed) by a thread up to ``ahead``
    chunks before they are used: file reads release the GIL, so reading overlaps parsing."""
    bio, done = r1.bio, threading.Event()
    assert bio is not None
    slots: queue.Queue[bytes | BaseException | None] = queue.Queue(maxsize=ahead)

    def read() -> None:
        try:
            for pos in order:
                ch = r1.chunks[pos]
                bio.seek(ch.datapos)
                data = bio.read(ch.datasize)
                if len(data) != ch.datasize:
                    raise EOFError(f"the chunk at byte {pos} is cut short")
                if done.is_set():
                    return
                slots.put(data if ch.decompressor is _PLAIN else ch.decompressor(data))
            slots.put(None)
        except BaseException as exc:  # noqa: BLE001 - raised again by the consumer
            slots.put(exc)

    reader = threading.Thread(target=read, name="navviz-bag-read", daemon=True)
    reader.start()
    try:
        while (item := slots.get()) is not None:
            if isinstance(item, BaseException):
                raise item
            yield item
    finally:
        done.set()
        while reader.is_alive():  # unblock a reader waiting on a full queue
            with contextlib.suppress(queue.Empty):
                slots.get(timeout=0.05)
        reader.join()


def chunk_messages(reader: AnyReader, conns: Collection[Connection]) -> Generator[tuple[Connection, int, bytes | memoryview], None, None]:
    """``(connection, time_ns, raw)`` of ``conns`` in time order, like ``AnyReader.messages``;
    ``raw`` is a zero-copy view into its chunk's data (read once, kept alive by the views)."""
    r1 = _ros1(reader)
    if r1 is None:
        yield from reader.messages(connections=conns)
        return
    by_id = {c.id: c for c in conns}
    entries = list(heapq.merge(*(r1.indexes[i] for i in by_id)))
    order = [e.chunk_pos for k, e in enumerate(entries) if k == 0 or e.chunk_pos != entries[k - 1].chunk_pos]
    chunks = _chunks_ahead(r1, order)
    current, buf = -1, b""  # the chunk in ``buf``: its position, its data
    try:
        for entry in entries:
            if entry.chunk_pos != current:
                buf, current = next(chunks), entry.chunk_pos
            conn_id, start, size = _message_at(buf, entry.offset, len(buf))
            yield by_id[conn_id], entry.time, memoryview(buf)[start:start + size]
    finally:
        chunks.close()


def small_messages(reader: AnyReader, conns: Collection[Connection]) -> Iterator[tuple[Connection, int, bytes]]:
    """``(connection, time_ns, raw)`` of ``conns`` in time order, like ``AnyReader.messages``,
    each record read alone when its chunk is uncompressed."""
    r1 = _ros1(reader)
    if r1 is None or any(ch.decompressor is not _PLAIN for ch in r1.chunks.values()):
        yield from reader.messages(connections=conns)
        return
    assert r1.bio is not None
    fd = r1.bio.fileno()
    by_id = {c.id: c for c in conns}
    for entry in heapq.merge(*(r1.indexes[i] for i in by_id)):
        ch = r1.chunks[entry.chunk_pos]
        pos, left = ch.datapos + entry.offset, ch.datasize - entry.offset
        buf = os.pread(fd, min(_SMALL_READ, left), pos)
        try:
            conn_id, start, size = _message_at(buf, 0, len(buf))
        except (io.UnsupportedOperation, struct.error, IndexError):
            buf = os.pread(fd, left, pos)  # a long record (or connection records first): read to the chunk's end
            conn_id, start, size = _message_at(buf, 0, len(buf))
        yield by_id[conn_id], entry.time, buf[start:start + size]
