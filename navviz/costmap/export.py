"""Cost-map outputs: a top-view picture, a height-field mesh, ROS ``map_server`` files.

Colours: the potential through the viridis map (dark = costly, yellow = the path); cells
nobody has seen are drawn half-faded to grey so unknown space never looks like free
space; obstacle cells are red.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from navviz.costmap.fusion import CostMap
from navviz.costmap.grid import top_view
from navviz.session import atomic_write_bytes

if TYPE_CHECKING:
    import trimesh

UNKNOWN_GREY = np.array([128, 128, 128], np.float32)
OBSTACLE_RGB = np.array([230, 40, 40], np.uint8)


def cell_colours(cost_map: CostMap) -> np.ndarray:
    """(X, Y, 3) uint8 RGB per cell (see the module docstring)."""
    p8 = np.round(cost_map.potential * 255).astype(np.uint8)
    rgb = cv2.applyColorMap(p8, cv2.COLORMAP_VIRIDIS)[..., ::-1].astype(np.float32)
    rgb[~cost_map.known] = 0.35 * rgb[~cost_map.known] + 0.65 * UNKNOWN_GREY
    out = np.round(rgb).astype(np.uint8)
    out[cost_map.obstacle_layer] = OBSTACLE_RGB
    return out


def _to_px(cost_map: CostMap, xy_m: np.ndarray, scale: int) -> np.ndarray:
    """Vehicle points (n, 2) to picture (col, row) pixels of ``render_cost_map``."""
    g = cost_map.grid
    X, Y = g.shape
    col = (g.y_max_m - xy_m[:, 1]) / g.cell_m * scale
    row = (g.x_max_m - xy_m[:, 0]) / g.cell_m * scale
    return np.stack([col, row], 1)


def render_cost_map(cost_map: CostMap, scale: int = 3, trajectory_xy_m: np.ndarray | None = None,
                    planned_xy_m: np.ndarray | None = None) -> np.ndarray:
    """Top view (forward up, left on the left), ``scale`` pixels per cell: (X*s, Y*s, 3) uint8 RGB.

    The vehicle is a red dot at its origin, the human ``trajectory_xy_m: (n, 2)`` green dots
    (as in the paper's figures), a ``planned_xy_m: (m, 2)`` path a white line.
    """
    img = np.ascontiguousarray(np.repeat(np.repeat(top_view(cell_colours(cost_map)), scale, 0), scale, 1))
    if planned_xy_m is not None and len(planned_xy_m) > 1:
        pts = np.round(_to_px(cost_map, np.asarray(planned_xy_m), scale)).astype(np.int32)
        cv2.polylines(img, [pts.reshape(-1, 1, 2)], False, (255, 255, 255), max(1, scale // 2), cv2.LINE_AA)
    if trajectory_xy_m is not None:
        for c, r in np.round(_to_px(cost_map, np.asarray(trajectory_xy_m)[::3], scale)).astype(int):
            cv2.circle(img, (int(c), int(r)), max(1, scale // 2), (40, 220, 60), -1, cv2.LINE_AA)
    c, r = np.round(_to_px(cost_map, np.zeros((1, 2)), scale)[0]).astype(int)
    cv2.circle(img, (int(c), int(r)), 2 * scale, (255, 0, 0), -1, cv2.LINE_AA)
    return img


def cost_map_mesh(cost_map: CostMap, height_m_per_cost: float = 0.15) -> trimesh.Trimesh:
    """Height field over the cell centres (vehicle frame metres, z = cost * scale), two
    triangles per cell quad, vertex colours from ``cell_colours`` (RGBA uint8)."""
    X, Y = cost_map.shape
    x, y = cost_map.grid.centres()
    xx, yy = np.meshgrid(x, y, indexing="ij")
    verts = np.stack([xx, yy, cost_map.cost.astype(np.float64) * height_m_per_cost], -1).reshape(-1, 3)
    i = np.arange(X * Y).reshape(X, Y)
    a, b, c, d = i[:-1, :-1].ravel(), i[1:, :-1].ravel(), i[1:, 1:].ravel(), i[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])  # counter-clockwise from above
    rgba = np.concatenate([cell_colours(cost_map).reshape(-1, 3), np.full((X * Y, 1), 255, np.uint8)], 1)
    import trimesh  # imported here: 1 s of start-up for every navviz command otherwise

    return trimesh.Trimesh(vertices=verts, faces=faces, vertex_colors=rgba, process=False)


def ros_map_image(cost_map: CostMap, unknown_value: int = 205) -> np.ndarray:
    """(Y, X) uint8 PGM pixels for ``map_server`` (negate 0): 255 * potential on known
    cells, ``unknown_value`` elsewhere; row 0 is the left edge (max y), column 0 x_min."""
    val = np.round(cost_map.potential * 255).astype(np.uint8)
    val[~cost_map.known] = unknown_value
    return np.ascontiguousarray(val.T[::-1])


def save_ros_map(cost_map: CostMap, stem: Path | str, occupied_thresh: float = 0.65,
                 free_thresh: float = 0.196) -> tuple[Path, Path]:
    """Write ``stem.pgm`` and ``stem.yaml`` in the ROS ``map_server`` format; returns both paths.

    Occupancy = (255 - pixel) / 255 = 1 - potential, so cells with potential below 0.35
    are occupied and above 0.804 free (``mode: trinary``); unknown cells read as unknown.
    The map frame is the vehicle frame of the frame: ``origin`` is the (x_min, y_min)
    corner, yaw 0.
    """
    stem = Path(stem)
    img = ros_map_image(cost_map)
    h, w = img.shape
    pgm = f"P5\n# navviz cost map, vehicle frame\n{w} {h}\n255\n".encode() + img.tobytes()
    g = cost_map.grid
    yaml = (f"image: {stem.name}.pgm\nmode: trinary\nresolution: {g.cell_m:.6f}\n"
            f"origin: [{g.x_min_m:.6f}, {g.y_min_m:.6f}, 0.0]\nnegate: 0\n"
            f"occupied_thresh: {occupied_thresh}\nfree_thresh: {free_thresh}\n")
    pgm_path, yaml_path = stem.with_name(stem.name + ".pgm"), stem.with_name(stem.name + ".yaml")
    atomic_write_bytes(pgm_path, pgm)
    atomic_write_bytes(yaml_path, yaml.encode())
    return pgm_path, yaml_path
