"""The navigation cost map: path potential from the image, obstacle potential from the laser.

On the vehicle-frame grid (``GridConfig``; arrays (X, Y), x forward, y left):

- ``P`` (path layer, [0, 1]): the path probability image sampled at the cell centres on
  the flat ground (``path_to_ground``); ``V`` (seen) marks the cells it is defined on.
  Two near-field rules add to ``V``: ``near_fill_m`` continues each grid column's
  nearest visible cell straight back (along -x, to the rear axle) over at most that many
  metres, the ground between the vehicle and the bottom of the view (the model's own
  prediction at the view's near edge, extended); ``ego_box_m`` gives the vehicle's own
  footprint ``P = 1`` where neither covers it (it stands there).
- ``O`` (obstacle layer, bool): cells holding at least ``min_points`` laser points with
  ``obstacle_min_z_m <= z <= obstacle_max_z_m``.
- positive kernel: ``P_s = (G * (P V)) / (G * V)`` on V, a normalised Gaussian blur with
  ``path_sigma_m`` that ignores cells outside V (no darkening at the border of the view);
- negative kernel: ``O_s = exp(-d^2 / (2 obstacle_sigma_m^2))`` with ``d`` the distance
  (m, 5x5 chamfer) from the cell centre to the nearest obstacle cell centre (the peak-normalised
  Gaussian of the nearest obstacle; 1 on obstacle cells, 0 without obstacles);
- potential ``p = clip(B - O_s, 0, 1)`` with ``B = P_s`` on V and ``B = p_unknown`` off V;
- cost ``= -log(p + eps)``; ``known = V | O``.

``trajectory_nll`` is the paper's Table III measure: the mean of ``-log(p + eps)`` over
the poses of a trajectory, each taken at the cell it lies in (``p_unknown`` off the grid).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from navviz.costmap.grid import GridConfig
from navviz.costmap.ground import cast_obstacles, ground_projection
from navviz.errors import NavvizError
from navviz.session import Calibration, LaserScan


@dataclass(frozen=True)
class CostMapConfig:
    """Settings of the cost map (the grid, the obstacle band, the two kernels)."""

    grid: GridConfig = field(default_factory=GridConfig)
    obstacle_min_z_m: float = 0.2  # obstacle band bottom (above kerbs and ground noise)
    obstacle_max_z_m: float = 2.0  # obstacle band top (the vehicle passes under higher things)
    min_points: int = 1  # laser points that make a cell an obstacle
    path_sigma_m: float = 0.4  # positive Gaussian kernel on the path layer
    obstacle_sigma_m: float = 0.6  # negative Gaussian kernel around obstacle cells
    p_unknown: float = 0.5  # potential of cells nobody has seen (the prior)
    eps: float = 1e-3  # cost = -log(p + eps), so the cost is at most -log(eps) = 6.9
    max_range_m: float = 30.0  # the path layer is trusted out to this range
    near_fill_m: float = 4.0  # continue the view's near edge back towards the vehicle (0: off)
    ego_box_m: tuple[float, float, float] | None = (-0.8, 3.6, 1.6)  # x from, x to, width; None: off

    def __post_init__(self) -> None:
        if not 0.0 <= self.obstacle_min_z_m < self.obstacle_max_z_m:
            raise NavvizError(f"CostMapConfig: obstacle band {self.obstacle_min_z_m}..{self.obstacle_max_z_m} m is empty")
        for name in ("path_sigma_m", "obstacle_sigma_m", "eps", "max_range_m"):
            if not getattr(self, name) > 0:
                raise NavvizError(f"CostMapConfig.{name} must be > 0, got {getattr(self, name)}")
        if not 0.0 <= self.p_unknown <= 1.0:
            raise NavvizError(f"CostMapConfig.p_unknown must be in [0, 1], got {self.p_unknown}")
        if self.near_fill_m < 0:
            raise NavvizError(f"CostMapConfig.near_fill_m must be >= 0, got {self.near_fill_m}")
        if self.min_points < 1:
            raise NavvizError(f"CostMapConfig.min_points must be >= 1, got {self.min_points}")
        if self.ego_box_m is not None and not (len(self.ego_box_m) == 3 and self.ego_box_m[1] > self.ego_box_m[0]
                                               and self.ego_box_m[2] > 0):
            raise NavvizError(f"CostMapConfig.ego_box_m: expected (x_from, x_to > x_from, width > 0), got {self.ego_box_m}")


@dataclass(frozen=True)
class CostMap:
    """A navigation cost map on ``grid``; every layer is (X, Y), x forward, y left.

    ``potential`` float32 in [0, 1]; ``cost`` float32 = -log(potential + eps);
    ``path_layer`` float32 the path probability on the ground (0 where unseen);
    ``obstacle_layer`` bool; ``known`` bool (seen by the camera or holding an obstacle);
    ``obstacle_distance_m`` float32 distance to the nearest obstacle cell (inf if none).
    """

    grid: GridConfig
    potential: np.ndarray
    cost: np.ndarray
    path_layer: np.ndarray
    obstacle_layer: np.ndarray
    known: np.ndarray
    obstacle_distance_m: np.ndarray
    config: CostMapConfig

    @property
    def shape(self) -> tuple[int, int]:
        return self.grid.shape

    def cell_of(self, xy_vehicle_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cells ``(n, 2)`` [ix, iy] of vehicle-frame points (n, 2) and their ``inside`` mask."""
        return self.grid.cell_of(xy_vehicle_m)

    def potential_at(self, xy_vehicle_m: np.ndarray) -> np.ndarray:
        """(n,) float32 potential at the cells of the points; ``p_unknown`` off the grid."""
        ixy, inside = self.cell_of(xy_vehicle_m)
        return np.where(inside, self.potential[ixy[:, 0], ixy[:, 1]], np.float32(self.config.p_unknown))

    def cost_at(self, xy_vehicle_m: np.ndarray) -> np.ndarray:
        """(n,) float32 cost at the points' cells (-log(p_unknown + eps) off the grid)."""
        return -np.log(self.potential_at(xy_vehicle_m) + np.float32(self.config.eps))


def obstacle_distance(obstacles: np.ndarray, cell_m: float) -> np.ndarray:
    """(X, Y) float32 metres from each cell centre to the nearest obstacle cell (inf if none).

    OpenCV's 5x5 chamfer distance: within 0.15 cells of the exact Euclidean distance and
    6x faster than the exact transform at 150 x 150 cells.
    """
    if not obstacles.any():
        return np.full(obstacles.shape, np.inf, np.float32)
    free = np.where(obstacles, 0, 255).astype(np.uint8)
    return cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_5) * np.float32(cell_m)


def _blur(a: np.ndarray, sigma_cells: float) -> np.ndarray:
    k = 2 * int(np.ceil(3 * sigma_cells)) + 1
    return cv2.GaussianBlur(a, (k, k), sigma_cells, borderType=cv2.BORDER_CONSTANT)


def fuse(P: np.ndarray, V: np.ndarray, obstacles: np.ndarray, config: CostMapConfig,
         blurred_V: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(potential, obstacle_distance_m)`` from the layers (see the module docstring);
    ``blurred_V`` is ``G * V`` when the caller has it (it depends on V only)."""
    c = config.grid.cell_m
    Vf = V.astype(np.float32)
    num = _blur(P * Vf, config.path_sigma_m / c)
    den = _blur(Vf, config.path_sigma_m / c) if blurred_V is None else blurred_V
    Ps = np.where(V, num / np.maximum(den, 1e-6), np.float32(config.p_unknown))
    d = obstacle_distance(obstacles, c)
    Os = np.exp(-(d**2) / np.float32(2 * config.obstacle_sigma_m**2))
    return np.clip(Ps - Os, 0.0, 1.0).astype(np.float32), d


class CostMapBuilder:
    """Builds cost maps for one camera: the cell geometry is computed once here, so each
    ``build`` is a warp, a laser cast and the two kernels. Safe to share between threads."""

    def __init__(self, calibration: Calibration, config: CostMapConfig = CostMapConfig()) -> None:
        self.calibration, self.config = calibration, config
        self.projection = ground_projection(calibration, config.grid, config.max_range_m, config.near_fill_m)
        x, y = config.grid.centres()
        self.ego = np.zeros(config.grid.shape, bool)
        if config.ego_box_m is not None:
            x0, x1, width = config.ego_box_m
            self.ego = ((x >= x0) & (x <= x1))[:, None] & (np.abs(y) <= width / 2)[None, :]
        covered = self.projection.visible | self.projection.near
        self.ego_only = self.ego & ~covered
        self.seen = covered | self.ego
        self.blurred_seen = _blur(self.seen.astype(np.float32), config.path_sigma_m / config.grid.cell_m)

    def path_layer(self, path_prob: np.ndarray) -> np.ndarray:
        """(X, Y) float32 path layer P with the near-field rules (0 off ``seen``)."""
        P = self.projection.sample(path_prob)
        self.projection.fill_near(P)
        P[self.ego_only] = 1.0
        return P

    def build(self, path_prob: np.ndarray, scan: LaserScan) -> CostMap:
        """The cost map of one frame from its path probability ``(H, W) float32`` in [0, 1]
        and its laser scan (vehicle frame)."""
        cfg = self.config
        prob = np.asarray(path_prob, dtype=np.float32)
        if prob.shape != tuple(self.calibration.image_hw):
            raise NavvizError(f"path_prob: expected shape {self.calibration.image_hw}, got {prob.shape}")
        P = self.path_layer(np.clip(prob, 0.0, 1.0))
        counts = cast_obstacles(scan.points_vehicle_m, cfg.grid, cfg.obstacle_min_z_m, cfg.obstacle_max_z_m)
        obstacles = counts >= cfg.min_points
        potential, dist = fuse(P, self.seen, obstacles, cfg, self.blurred_seen)
        cost = -np.log(potential + np.float32(cfg.eps))
        return CostMap(cfg.grid, potential, cost, P, obstacles, self.seen | obstacles, dist, cfg)


def build_cost_map(
    path_prob: np.ndarray, scan: LaserScan, calibration: Calibration, config: CostMapConfig = CostMapConfig()
) -> CostMap:
    """The cost map of one frame from its path probability ``(H, W) float32`` in [0, 1]
    and its laser scan (vehicle frame). For many frames keep a ``CostMapBuilder``."""
    return CostMapBuilder(calibration, config).build(path_prob, scan)


def trajectory_nll(cost_map: CostMap, xy_vehicle_m: np.ndarray) -> float:
    """Mean of -log(p + eps) over the poses ``(n, 2)`` (vehicle frame metres); NaN if n = 0.

    The paper's trajectory cost (Table III); ``exp(-nll)`` is the probability it quotes.
    """
    xy = np.asarray(xy_vehicle_m, dtype=np.float64).reshape(-1, 2)
    if len(xy) == 0:
        return float("nan")
    return float(np.mean(cost_map.cost_at(xy)))
