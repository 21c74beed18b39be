"""A tf tree from /tf_static (fixed edges) and /tf (time series), REP-103/105 frames.

``TfTree.static(a, b)`` is ``T_a_b`` (maps frame-b points into frame a) through the static
edges; ``TfTree.dynamic_chain(root, child)`` samples a chain with moving edges at the stamps of
its fastest edge, interpolating the others (translation linearly, rotation by yaw/pitch/roll
is not needed: each moving edge is interpolated as a planar pose plus z, the vehicle case).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from navviz.geometry import invert_T
from navviz.io.rosmsgs import T_to_xyz_yaw
from navviz.io.timematch import interp_xyz_yaw


def _planar_T(xyz_yaw: np.ndarray) -> np.ndarray:
    c, s = np.cos(xyz_yaw[3]), np.sin(xyz_yaw[3])
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = xyz_yaw[:3]
    return T


@dataclass
class TfTree:
    """Edges child -> (parent, T_parent_child); moving edges as stamped planar poses."""

    static_edges: dict[str, tuple[str, np.ndarray]] = field(default_factory=dict)
    moving: dict[tuple[str, str], list[tuple[float, np.ndarray]]] = field(default_factory=lambda: defaultdict(list))

    def add_static(self, parent: str, child: str, T_parent_child: np.ndarray) -> None:
        self.static_edges[child.lstrip("/")] = (parent.lstrip("/"), T_parent_child)

    def add_moving(self, parent: str, child: str, t_s: float, T_parent_child: np.ndarray) -> None:
        self.moving[(parent.lstrip("/"), child.lstrip("/"))].append((t_s, T_to_xyz_yaw(T_parent_child)))

    def _to_root(self, frame: str) -> list[tuple[str, np.ndarray]]:
        """[(frame, T_frame_child)...] from ``frame`` up the static edges to its root."""
        chain, cur, T = [(frame, np.eye(4))], frame, np.eye(4)
        while cur in self.static_edges and len(chain) < 64:
            parent, T_pc = self.static_edges[cur]
            T = T_pc @ T
            chain.append((parent, T))
            cur = parent
        return chain

    def static(self, a: str, b: str) -> np.ndarray | None:
        """``T_a_b`` through the static edges, or None when a and b are not connected."""
        a, b = a.lstrip("/"), b.lstrip("/")
        up_a, up_b = dict(self._to_root(a)), self._to_root(b)
        for frame, T_frame_b in up_b:
            if frame in up_a:
                return invert_T(up_a[frame]) @ T_frame_b
        return None

    def moving_path(self, root: str, child: str) -> list[tuple[str, str]] | None:
        """The moving edges (parent, child) from ``root`` down to ``child``, or None."""
        by_child = {c: p for (p, c) in self.moving}
        path: list[tuple[str, str]] = []
        cur = child.lstrip("/")
        while cur != root.lstrip("/"):
            if cur not in by_child or len(path) > 16:
                return None
            path.append((by_child[cur], cur))
            cur = by_child[cur]
        return path[::-1]

    def dynamic_chain(self, root: str, child: str) -> tuple[np.ndarray, np.ndarray] | None:
        """Stamps ``(P,)`` and ``T_root_child`` as ``(P, 4)`` x, y, z, yaw, or None without a chain."""
        path = self.moving_path(root, child)
        if not path:
            return None
        series = []
        for edge in path:
            rows = sorted(self.moving[edge], key=lambda r: r[0])
            series.append((np.array([r[0] for r in rows]), np.array([r[1] for r in rows])))
        t = max(series, key=lambda s: len(s[0]))[0]
        out = np.empty((len(t), 4))
        for i, ti in enumerate(t):
            T = np.eye(4)
            for st, xyz_yaw in series:
                T = T @ _planar_T(interp_xyz_yaw(st, xyz_yaw, [ti])[0] if len(st) > 1 else xyz_yaw[0])
            out[i] = T_to_xyz_yaw(T)
        return t, out
