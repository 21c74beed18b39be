"""Where the UI calls into the core stages: one small function per job the page needs
(route points, alignment, instruction, path prediction, cost map, weak label).

The stages are part of this package, so they are imported plainly: a broken stage fails
loudly instead of being hidden behind a fallback.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from navviz import costmap as _costmap
from navviz import labels as _labels
from navviz import model as _model
from navviz import route as _route
from navviz.session import Calibration, Session


# -- route points and alignment --------------------------------------------------------
def route_geometry(session: Session, alignment: Any | None = None) -> _route.RoutePoints:
    """The route points the alignment indexes into."""
    settings = getattr(alignment, "settings", None) or _route.AlignSettings()
    return _route.session_route_points(session, settings)


def load_alignment(session: Session) -> tuple[Any, int]:
    """(alignment, revision) from the session's store (computed and saved if missing)."""
    return _route.load_alignment(session.folder, save=True)


def make_aligner(session: Session, alignment: Any) -> Any:
    """The route stage's incremental Aligner, primed with the alignment's pins."""
    aligner = _route.session_aligner(session, alignment.settings, tuple(alignment.pins))
    aligner.solve()  # prime the block cache, so the next edit re-solves only its blocks
    return aligner


def pin_type() -> Any:
    return _route.Pin


def conflict_type() -> type[Exception]:
    return _route.AlignmentConflict


def save_alignment(folder: Path, alignment: Any, expected_revision: int | None) -> int:
    """Save through the route stage's store; raises its AlignmentConflict on a conflict."""
    return int(_route.save_alignment(folder, alignment, expected_revision=expected_revision))


# -- instruction -----------------------------------------------------------------------
def make_renderer(session: Session, alignment: Any) -> Any:
    """The route stage's InstructionRenderer for a session (kept per opened session)."""
    return _route.InstructionRenderer.for_session(session, getattr(alignment, "settings", None))


def instruction_image(session: Session, alignment: Any, rp: Any, frame: int, gps_xy_m: np.ndarray,
                      offset_m_rad: tuple[float, float, float], fake: str | None,
                      renderer: Any = None) -> tuple[np.ndarray, np.ndarray, float]:
    """The instruction as the model sees it: ((S, S, 3) uint8 RGB, centre xy (2,) metres,
    heading radians). Centred on the GPS position plus ``offset_m_rad`` = (lateral m,
    longitudinal m, yaw rad), turned to the aligned route heading."""
    lat, lon, yaw = offset_m_rad
    inst = _route.frame_instruction(session, alignment, frame, source="gps", offset=_route.Offset(lat, lon, yaw),
                                    fake=fake, renderer=renderer)
    return inst.image, np.asarray(inst.center_xy_m, np.float64), float(inst.heading_rad)


# -- prediction ------------------------------------------------------------------------
class Predictors:
    """Loaded path predictors by variant, shared by every page (loaded once, thread-safe)."""

    def __init__(self) -> None:
        self._loaded: dict[str, Any] = {}
        self._geometric: dict[tuple, np.ndarray] = {}  # the geometric band per (camera, direction)

    def variants(self) -> list[str]:
        """The shipped variants whose weights are present, and the geometric baseline."""
        out = [v for v in _model.SHIPPED if (_model.WEIGHTS_DIR / f"{v}.safetensors").is_file()]
        return out + ["geometric"]

    def default(self) -> str:
        vs = self.variants()
        return _model.DEFAULT_VARIANT if _model.DEFAULT_VARIANT in vs else vs[0]

    def get(self, variant: str) -> Any | None:
        """The predictor of ``variant``, or None for the geometric baseline."""
        if variant == "geometric":
            return None
        if variant not in self._loaded:
            self._loaded[variant] = _model.Predictor.load(_model.shipped_weights(variant))
        return self._loaded[variant]


def arc_centreline(direction: str, length_m: float = 20.0, n: int = 40) -> np.ndarray:
    """(n, 2) vehicle-frame centre line going straight or turning with radius 8 m."""
    s = np.linspace(0.0, length_m, n)
    if direction == "straight":
        return np.stack([s, np.zeros(n)], 1)
    r = 8.0 if direction == "left" else -8.0
    straight = np.clip(s, 0, 8.0)
    th = np.clip(s - 8.0, 0, np.pi / 2 * abs(r)) / r
    x = straight + r * np.sin(th)
    y = r * (1 - np.cos(th))
    extra = np.clip(s - 8.0 - np.pi / 2 * abs(r), 0, None)
    return np.stack([x, y + np.sign(r) * extra], 1)


def pixel_ground(calibration: Calibration) -> Any:
    """Each pixel's flat-ground point (``navviz.labels.pixel_ground_xy``), made once per camera."""
    return _labels.pixel_ground_xy(calibration)


def band_mask(centre_vehicle_xy_m: np.ndarray, width_m: float, calibration: Calibration,
              max_distance_m: float = 30.0, ground: Any | None = None) -> np.ndarray:
    """(H, W) bool: a ground band along a vehicle-frame centre line projected into the image."""
    return _labels.footprint_mask(centre_vehicle_xy_m, width_m, calibration, max_distance_m, pixel_ground=ground)


def predict_paths(predictors: Predictors, variant: str, images: list[np.ndarray], instructions: list[np.ndarray],
                  directions: list[str], calibration: Calibration, ground: Any | None = None) -> list[np.ndarray]:
    """(H, W) float32 path probabilities, one per (image, instruction); the geometric
    variant is a 3 m band along the instructed direction (the same for every frame)."""
    predictor = predictors.get(variant)
    if predictor is not None:
        if len(images) == 1:
            return [predictor.predict(images[0], instructions[0])]
        return list(predictor.predict_batch(images, instructions))  # lists: a repeated image is resized once
    out = []
    for d in directions:
        # by value: an id() is reused once a closed session's calibration is freed
        key = (tuple(calibration.image_hw), calibration.K.tobytes(), calibration.dist.tobytes(),
               calibration.T_vehicle_camera.tobytes(), d)
        if key not in predictors._geometric:
            predictors._geometric[key] = band_mask(arc_centreline(d), 3.0, calibration, ground=ground).astype(np.float32)
        out.append(predictors._geometric[key])
    return out


# -- weak label, cost map --------------------------------------------------------------
def weak_path_mask(session: Session, frame: int) -> np.ndarray:
    """The real path mask (H, W) bool of a frame."""
    return _labels.weak_label(session, frame).path_mask


def costmap_tools(calibration: Calibration) -> tuple[Any, Any]:
    """(CostMapBuilder, planner Lattice) made once per camera."""
    builder = _costmap.CostMapBuilder(calibration)
    return builder, _costmap.build_lattice(_costmap.PlannerConfig(), builder.config.grid)


def cost_map(path_prob: np.ndarray, session: Session, frame: int, tools: tuple[Any, Any] | None,
             scan: Any | None = None) -> Any | None:
    """The frame's cost map (navviz.costmap.CostMap), or None without tools; ``scan`` is the
    frame's laser scan if already read."""
    if tools is None:
        return None
    return tools[0].build(path_prob, session.laser(frame) if scan is None else scan)


def plan(cm: Any, direction: str | None, tools: tuple[Any, Any] | None) -> np.ndarray | None:
    """(n, 2) vehicle-frame planned path on a cost map, or None."""
    if cm is None or tools is None:
        return None
    return np.asarray(_costmap.plan_path(cm, direction, lattice=tools[1]).xy_vehicle_m)


def trajectory_nll(cm: Any, xy_vehicle_m: np.ndarray) -> float:
    """NLL of the human's future trajectory on the cost map (NaN without one)."""
    if cm is None or len(xy_vehicle_m) < 2:
        return float("nan")
    return float(_costmap.trajectory_nll(cm, xy_vehicle_m))


def cost_map_cells(cm: Any, height_m_per_cost: float = 0.15,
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
