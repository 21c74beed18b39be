"""Oriented boxes: the one solid primitive of the simulated world (static and moving)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Boxes:
    """Oriented boxes (yaw about z): ``center_xy (n, 2)``, ``z_range (n, 2)`` bottom/top,
    ``half_lw (n, 2)`` half length (along yaw) / half width, ``yaw (n,)``, ``cls (n,) uint8``,
    ``instance (n,) int32`` (> 0; parts of one object share it), ``rgb (n, 3) float32`` 0..1."""

    center_xy: np.ndarray
    z_range: np.ndarray
    half_lw: np.ndarray
    yaw: np.ndarray
    cls: np.ndarray
    instance: np.ndarray
    rgb: np.ndarray

    def __len__(self) -> int:
        return len(self.yaw)

    @staticmethod
    def empty() -> Boxes:
        return Boxes(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.uint8),
                     np.zeros(0, np.int32), np.zeros((0, 3), np.float32))

    @staticmethod
    def concat(parts: list[Boxes]) -> Boxes:
        return Boxes(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                       ("center_xy", "z_range", "half_lw", "yaw", "cls", "instance", "rgb")))

    def corners_xy(self) -> np.ndarray:
        """(n, 4, 2) footprint corners in world metres."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        sx = np.array([1, 1, -1, -1])[None] * self.half_lw[:, :1]
        sy = np.array([1, -1, -1, 1])[None] * self.half_lw[:, 1:]
        x = self.center_xy[:, :1] + c[:, None] * sx - s[:, None] * sy
        y = self.center_xy[:, 1:] + s[:, None] * sx + c[:, None] * sy
        return np.stack([x, y], -1)


def rect_corners(center_xy: np.ndarray, yaw: float, half_l: float, half_w: float) -> np.ndarray:
    """(4, 2) corners of one rectangle (same order as ``Boxes.corners_xy``)."""
    c, s = np.cos(yaw), np.sin(yaw)
    local = np.array([[half_l, half_w], [half_l, -half_w], [-half_l, -half_w], [-half_l, half_w]])
    return center_xy + local @ np.array([[c, s], [-s, c]])


def overlaps(quad_xy: np.ndarray, quads_xy: np.ndarray) -> np.ndarray:
    """(n,) bool: does the rectangle ``quad_xy (4, 2)`` overlap each of ``quads_xy (n, 4, 2)``?
    Separating-axis test on the edge normals of both rectangles."""
    out = np.ones(len(quads_xy), bool)
    for k in range(2):
        e = quad_xy[k + 1] - quad_xy[k]
        axes = [np.broadcast_to(np.array([-e[1], e[0]]), (len(quads_xy), 2))]
        f = quads_xy[:, k + 1] - quads_xy[:, k]
        axes.append(np.stack([-f[:, 1], f[:, 0]], 1))
        for ax in axes:
            pa = np.einsum("ij,nj->ni", quad_xy, ax)
            pb = np.einsum("nij,nj->ni", quads_xy, ax)
            out &= (pa.max(1) > pb.min(1)) & (pb.max(1) > pa.min(1))
    return out
