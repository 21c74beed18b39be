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
