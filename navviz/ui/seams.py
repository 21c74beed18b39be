"""Where the alignment editor and the scene call into the core stages (the per-frame work
goes through ``navviz.frame``).

The stages are part of this package, so they are imported plainly: a broken stage fails
loudly instead of being hidden behind a fallback.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from navviz import route as _route
from navviz.costmap import CostMap
from navviz.route import Alignment
from navviz.session import Session


# -- alignment -------------------------------------------------------------------------
def load_alignment(session: Session) -> tuple[Alignment, int]:
    """(alignment, revision) from the session's store (computed and saved if missing)."""
    return _route.load_alignment(session.folder, save=True)


def make_aligner(session: Session, alignment: Alignment) -> _route.Aligner:
    """The route stage's incremental Aligner, primed with the alignment's pins."""
    aligner = _route.session_aligner(session, alignment.settings, tuple(alignment.pins))
    aligner.solve()  # prime the block cache, so the next edit re-solves only its blocks
    return aligner


def pin_type() -> type[_route.Pin]:
    return _route.Pin


def conflict_type() -> type[Exception]:
    return _route.AlignmentConflict


def save_alignment(folder: Path, alignment: Alignment, expected_revision: int | None) -> int:
    """Save through the route stage's store; raises its AlignmentConflict on a conflict.
    ``expected_revision`` None: the page loaded no file (the store's revision 0)."""
    return int(_route.save_alignment(folder, alignment, expected_revision=expected_revision or 0))


def cost_map_cells(cm: CostMap | None, height_m_per_cost: float = 0.15,
                   xy: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """The cost map as a coloured height field of cells: ((n, 3) float32 vehicle-frame cell
    centres at z = cost * scale, (n, 3) uint8 colours of the cost-map stage), or None.
    ``xy``: the grid's (n, 2) cell centres in this order, if the caller keeps them."""
    if cm is None:
        return None
    from navviz.costmap.export import cell_colours

    if xy is None:
        x, y = cm.grid.centres()
        xx, yy = np.meshgrid(x, y, indexing="ij")
        xy = np.stack([xx.ravel(), yy.ravel()], 1)
    pts = np.empty((len(xy), 3), np.float32)
    pts[:, :2] = xy
    pts[:, 2] = (np.minimum(cm.cost, 8.0) * height_m_per_cost).ravel()
    return pts, cell_colours(cm).reshape(-1, 3)


def cost_map_top_view(cm: Any, future_xy_m: np.ndarray | None, planned_xy_m: np.ndarray | None,
                      scale: int = 3) -> np.ndarray | None:
    """The cost map as a flat picture (forward up, left on the left; the cost-map stage's
    ``render_cost_map``), or None without a cost map."""
    if cm is None:
        return None
    from navviz.costmap.export import render_cost_map

    return render_cost_map(cm, scale, future_xy_m, planned_xy_m)
