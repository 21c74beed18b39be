"""Opening a bag (ROS 1 ``.bag``, ROS 2 folder with sqlite3 or MCAP, plain ``.mcap`` / ``.db3``)
through rosbags' ``AnyReader``, and finding which topic plays which role.

Roles are found by message type when exactly one topic has it, else set with
``--topic ROLE=NAME``: ``camera`` (CompressedImage or Image), ``camera_info``, ``laser``
(PointCloud2), ``gps`` (NavSatFix, the low-cost receiver), ``rtk`` (NavSatFix, high accuracy,
only by ``--topic``), ``pose`` (Odometry; else the /tf chain).
"""

from __future__ import annotations

import sqlite3
import struct
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag1 import ReaderError as Reader1Error
from rosbags.rosbag2 import ReaderError as Reader2Error
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, TypesysError, get_typestore

from navviz.io.errors import ImportInputError

IMAGE_TYPES = ("sensor_msgs/msg/CompressedImage", "sensor_msgs/msg/Image")
ROLE_TYPES: dict[str, tuple[str, ...]] = {
    "camera": IMAGE_TYPES,
    "camera_info": ("sensor_msgs/msg/CameraInfo",),
    "laser": ("sensor_msgs/msg/PointCloud2",),
    "pose": ("nav_msgs/msg/Odometry",),
    "gps": ("sensor_msgs/msg/NavSatFix",),
    "rtk": ("sensor_msgs/msg/NavSatFix",),
}
AUTO_ROLES = ("camera", "camera_info", "laser", "pose", "gps")  # rtk only when named
TF_TYPE = "tf2_msgs/msg/TFMessage"
# what reading a damaged bag can raise inside rosbags (besides its own error types)
BAG_ERRORS = (AnyReaderError, Reader1Error, Reader2Error, SerdeError, TypesysError, struct.error, EOFError,
              sqlite3.DatabaseError, OSError, KeyError, IndexError, ValueError, AssertionError)


@contextmanager
def open_bag(path: Path) -> Iterator[AnyReader]:
    """An open ``AnyReader`` on ``path``; unreadable bags raise ``ImportInputError`` naming it."""
    if not path.exists():
        raise ImportInputError(path, "", "no such bag file or folder")
    try:
        # a ROS 1 bag carries its message definitions; only ROS 2 bags may need the default store (~1 s to build)
        default = None if path.suffix == ".bag" else get_typestore(Stores.ROS2_HUMBLE)
        reader = AnyReader([path], default_typestore=default)
        reader.open()
    except BAG_ERRORS as exc:
        raise ImportInputError(path, "", f"not a readable bag: truncated or corrupt? ({exc})") from None
    try:
        yield reader
    finally:
        reader.close()


def topic_types(reader: AnyReader) -> dict[str, str]:
    """topic -> message type of every connection in the bag."""
    return {c.topic: c.msgtype for c in reader.connections}


def _pick(role: str, cands: list[str], roles: dict[str, str]) -> list[str]:
    """Narrow the candidates of ``camera_info`` to the camera's namespace."""
    if role == "camera_info" and len(cands) > 1 and "camera" in roles:
        ns = roles["camera"].rsplit("/", 2)[0]
        near = [c for c in cands if c.startswith(ns + "/")]
        return near or cands
    return cands


def assign_roles(path: Path, types: dict[str, str], overrides: dict[str, str]) -> dict[str, str]:
    """role -> topic, from ``--topic`` overrides and unambiguous message types."""
    roles: dict[str, str] = {}
    for role, topic in overrides.items():
        if role not in ROLE_TYPES:
            raise ImportInputError(path, f"--topic {role}={topic}", f"unknown role (roles: {', '.join(ROLE_TYPES)})")
        if topic not in types:
            raise ImportInputError(path, topic, f"no such topic (the bag has: {', '.join(sorted(types))})")
        if types[topic] not in ROLE_TYPES[role]:
            raise ImportInputError(path, topic, f"is {types[topic]}, the {role} role needs {' or '.join(ROLE_TYPES[role])}")
        roles[role] = topic
    for role in AUTO_ROLES:
        if role in roles:
            continue
        taken = set(roles.values())
        cands = _pick(role, sorted(t for t, ty in types.items() if ty in ROLE_TYPES[role] and t not in taken), roles)
        if len(cands) > 1:
            raise ImportInputError(path, ", ".join(cands), f"{len(cands)} candidates for the {role} role; "
                                   f"choose one with --topic {role}=NAME")
        if cands:
            roles[role] = cands[0]
    for role, what in (("camera", "sensor_msgs/CompressedImage or Image"), ("camera_info", "sensor_msgs/CameraInfo"),
                       ("laser", "sensor_msgs/PointCloud2")):
        if role not in roles:
            raise ImportInputError(path, "", f"no {role} topic ({what}); topics: {', '.join(sorted(types)) or 'none'}")
    return roles


def tf_topics(types: dict[str, str]) -> tuple[list[str], list[str]]:
    """(static, dynamic) tf topics: TFMessage topics whose name ends in tf_static, and the rest."""
    tf = [t for t, ty in types.items() if ty == TF_TYPE]
    return [t for t in tf if t.endswith("tf_static")], [t for t in tf if not t.endswith("tf_static")]
