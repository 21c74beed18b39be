"""The vehicle-frame ground grid of the cost map.

Cell (ix, iy) covers x in [x_min + ix * cell, x_min + (ix + 1) * cell) and the same in y;
arrays are indexed ``[ix, iy]`` with shape (X, Y): ix grows forward (+x), iy grows to the
left (+y). ``top_view`` turns such an array into a picture with forward up and left on
the left.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navviz.errors import NavvizError


@dataclass(frozen=True)
class GridConfig:
    """Extent and resolution of the cost-map grid, vehicle frame, metres."""

    x_min_m: float = 0.0  # nearest edge (the rear axle is x = 0)
    x_max_m: float = 30.0  # farthest edge ahead
    y_min_m: float = -15.0  # right edge
    y_max_m: float = 15.0  # left edge
    cell_m: float = 0.2  # cell side

    def __post_init__(self) -> None:
        if not self.cell_m > 0:
            raise NavvizError(f"GridConfig.cell_m must be > 0, got {self.cell_m}")
        if not (self.x_max_m > self.x_min_m and self.y_max_m > self.y_min_m):
            raise NavvizError(f"GridConfig: empty extent x {self.x_min_m}..{self.x_max_m}, "
                              f"y {self.y_min_m}..{self.y_max_m}")
        if self.shape[0] * self.shape[1] > 25_000_000:
            raise NavvizError(f"GridConfig: {self.shape} cells is too many (coarser cell_m?)")

    @property
    def shape(self) -> tuple[int, int]:
        """(X, Y) number of cells along x (forward) and y (left)."""
        return (int(round((self.x_max_m - self.x_min_m) / self.cell_m)),
                int(round((self.y_max_m - self.y_min_m) / self.cell_m)))

    def cell_of(self, xy_vehicle_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cells of points ``xy_vehicle_m: (n, 2)``: ``(ixy: (n, 2) int64, inside: (n,) bool)``.

        Indices of points outside the grid are clipped to the border (check ``inside``).
        """
        xy = np.asarray(xy_vehicle_m, dtype=np.float64).reshape(-1, 2)
        ix = np.floor((xy[:, 0] - self.x_min_m) / self.cell_m).astype(np.int64)
        iy = np.floor((xy[:, 1] - self.y_min_m) / self.cell_m).astype(np.int64)
        X, Y = self.shape
        inside = (ix >= 0) & (ix < X) & (iy >= 0) & (iy < Y)
        return np.stack([np.clip(ix, 0, X - 1), np.clip(iy, 0, Y - 1)], axis=1), inside

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell centre coordinates: ``x_m: (X,)`` and ``y_m: (Y,)`` float64."""
        X, Y = self.shape
        return (self.x_min_m + (np.arange(X) + 0.5) * self.cell_m,
                self.y_min_m + (np.arange(Y) + 0.5) * self.cell_m)

    def cell_to_vehicle(self) -> np.ndarray:
        """(3, 3) A with [x, y, 1]^T = A @ [iy, ix, 1]^T: cell centres from (column, row) =
        (iy, ix) array coordinates, the order OpenCV warps use."""
        c = self.cell_m
        return np.array([[0.0, c, self.x_min_m + 0.5 * c], [c, 0.0, self.y_min_m + 0.5 * c], [0.0, 0.0, 1.0]])


def top_view(layer_xy: np.ndarray) -> np.ndarray:
    """An (X, Y, ...) grid array as a picture, (X, Y, ...) rows by columns, with forward up
    and left on the left: row 0 is the far edge, column 0 the left edge (a view)."""
    return layer_xy[::-1, ::-1]
