"""Reading the files of a session safely: regular files only, bounded sizes, image headers
checked before any pixel is decoded.

A FIFO where a file should be blocks ``open`` for ever, a link to ``/dev/zero`` reads until
memory runs out, and a 20000 x 20000 JPEG header makes the decoder allocate a gigabyte: every
read here opens without blocking, refuses anything but a regular file, caps the bytes read,
and reads an image's size from its header before decoding it. Each refusal is a
``SessionError`` naming the file.
"""

from __future__ import annotations

import os
import stat
import struct
from pathlib import Path

import cv2
import numpy as np

from navviz.errors import SessionError

MiB = 1 << 20
MAX_JSON_BYTES = 256 * MiB  # manifest, route, alignment: far above any real drive's
MAX_IMAGE_SIDE_PX = 16384  # camera image sides (and image_hw) above this are refused
MAX_MAP_PIXELS = 400_000_000  # plan-view map: 20000 x 20000 px, 1.2 GB decoded


def _open_regular(path: Path) -> int:
    """An fd on ``path`` opened without blocking; SessionError unless it is a regular file."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except FileNotFoundError:
        raise SessionError(path, "missing file") from None
    except IsADirectoryError:
        raise SessionError(path, "is a directory, expected a file") from None
    except OSError as exc:
        raise SessionError(path, f"cannot open ({exc.strerror or exc})") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        kind = ("a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
                else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a socket or special file")
        raise SessionError(path, f"is {kind}, expected a regular file")
    return fd


def check_regular(path: Path, max_bytes: int | None = None) -> int:
    """Size in bytes of ``path``; SessionError unless it is a regular file (of at most ``max_bytes``)."""
    fd = _open_regular(path)
    try:
        size = os.fstat(fd).st_size
    finally:
        os.close(fd)
    if max_bytes is not None and size > max_bytes:
        raise SessionError(path, f"{size} bytes, more than the {max_bytes} this file may have")
    return size


def read_bytes(path: Path, max_bytes: int = MAX_JSON_BYTES) -> bytes:
    """The bytes of regular file ``path`` (at most ``max_bytes``, else SessionError)."""
    fd = _open_regular(path)
    try:
        size = os.fstat(fd).st_size
        if size > max_bytes:
            raise SessionError(path, f"{size} bytes, more than the {max_bytes} this file may have")
        with os.fdopen(os.dup(fd), "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise SessionError(path, f"unreadable ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if len(data) > max_bytes:
        raise SessionError(path, f"more than the {max_bytes} bytes this file may have")
    return data


def read_text(path: Path, max_bytes: int = MAX_JSON_BYTES) -> str:
    """``read_bytes`` decoded as UTF-8 (SessionError if it is not)."""
    try:
        return read_bytes(path, max_bytes).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SessionError(path, f"not UTF-8 text ({exc})") from None


_SOF = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}


def jpeg_size(data: bytes) -> tuple[int, int] | None:
    """(height, width) from a JPEG's frame header, or None if no frame header is found."""
    if data[:2] != b"\xff\xd8":
        return None
    k = 2
    while k + 4 <= len(data):
        if data[k] != 0xFF:
            return None
        marker = data[k + 1]
        if marker == 0xFF:  # fill byte
            k += 1
            continue
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:
            k += 2
            continue
        (length,) = struct.unpack(">H", data[k + 2:k + 4])
        if marker in _SOF:
            if k + 9 > len(data) or length < 8:
                return None
            h, w = struct.unpack(">HH", data[k + 5:k + 9])
            return h, w
        if marker in (0xD9, 0xDA) or length < 2:  # end, or scan data before any frame header
            return None
        k += 2 + length
    return None


def png_size(data: bytes) -> tuple[int, int] | None:
    """(height, width) from a PNG's IHDR chunk, or None if it is not a PNG."""
    if data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR" or len(data) < 24:
        return None
    w, h = struct.unpack(">II", data[16:24])
    return h, w


def decode_image(path: Path, data: bytes, flags: int, expect_hw: tuple[int, int] | None = None,
                 max_pixels: int = MAX_IMAGE_SIDE_PX**2) -> np.ndarray:
    """Decode JPEG or PNG ``data`` (read from ``path``) after checking the header's size:
    ``expect_hw`` exactly when given, else at most ``max_pixels``. Returns cv2's array (BGR)."""
    hw = jpeg_size(data) or png_size(data)
    if hw is None:
        raise SessionError(path, "not a JPEG or PNG image (no readable image header)")
    if expect_hw is not None and hw != tuple(expect_hw):
        raise SessionError(path, f"expected {expect_hw[0]}x{expect_hw[1]} pixels, the header says {hw[0]}x{hw[1]}")
    if min(hw) < 1 or hw[0] * hw[1] > max_pixels:
        raise SessionError(path, f"image of {hw[0]}x{hw[1]} pixels, more than the {max_pixels} allowed")
    img = cv2.imdecode(np.frombuffer(data, np.uint8), flags)
    if img is None:
        raise SessionError(path, "image does not decode")
    if img.shape[:2] != hw:
        raise SessionError(path, f"decodes to {img.shape[0]}x{img.shape[1]} pixels, the header says {hw[0]}x{hw[1]}")
    return img
