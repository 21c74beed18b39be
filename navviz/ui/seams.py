"""Where the UI plugs into the core stages, with stand-ins until a stage has landed.

Every function here has one job the page needs (route points, alignment, instruction,
path prediction, cost map, weak label). Each calls the real stage when it is installed
(``navviz.route``, ``navviz.model``, ``navviz.labels``, ``navviz.costmap``); otherwise it
uses a small, clearly labelled stand-in so the page still shows something honest:
``STANDINS`` lists which are in use and the page prints it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from navviz.geometry import project_points, transform_points
from navviz.session import Calibration, Session

try:  # the route stage: alignment, instructions
    from navviz import route as _route
except Exception:  # noqa: BLE001 - a stage not installed (or broken) falls back to its stand-in
    _route = None
try:
    from navviz import model as _model
except Exception:  # noqa: BLE001
    _model = None
try:
    from navviz import labels as _labels
except Exception:  # noqa: BLE001
    _labels = None
try:
    from navviz import costmap as _costmap
except Exception:  # noqa: BLE001
    _costmap = None


def standins() -> list[str]:
    """The stages the page is running without (their stand-ins are in use; shown in the page)."""
    need = [("navviz.route", _route, "load_alignment"), ("navviz.model", _model, "Predictor"),
            ("navviz.labels", _labels, "weak_label"), ("navviz.costmap", _costmap, "build_cost_map")]
    return [name for name, mod, attr in need if not hasattr(mod, attr)]


# -- route points ----------------------------------------------------------------------
@dataclass(frozen=True)
class RouteGeom:
    """Route points in world metres ``xy_m: (K, 2)``, map pixels ``px: (K, 2)``, arc
    length ``s_m: (K,)`` and heading ``heading_rad: (K,)`` (the route stage's RoutePoints)."""

    xy_m: np.ndarray
    px: np.ndarray
    s_m: np.ndarray
    heading_rad: np.ndarray


def route_geometry(session: Session, alignment: Any | None = None) -> Any:
    """The route points the alignment indexes into (``navviz.route.RoutePoints``)."""
    if _route is not None and hasattr(_route, "session_route_points"):
        settings = getattr(alignment, "settings", None) or _route.AlignSettings()
        return _route.session_route_points(session, settings)
    georef = session.manifest.georef
    xy = georef.px_to_world(session.route.points_px)
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    s_new = np.arange(0.0, s[-1] + 1e-9, 2.0)
    xy_new = np.stack([np.interp(s_new, s, xy[:, 0]), np.interp(s_new, s, xy[:, 1])], 1)
    d = np.gradient(xy_new, axis=0) if len(xy_new) > 1 else np.array([[1.0, 0.0]])
    return RouteGeom(xy_new, georef.world_to_px(xy_new), s_new, np.arctan2(d[:, 1], d[:, 0]))


# -- alignment -------------------------------------------------------------------------
@dataclass(frozen=True)
class NearestAlignment:
    """Stand-in alignment: every frame to its nearest route point (no DTW, no pins)."""

    route_index: np.ndarray
    s_m: np.ndarray
    heading_rad: np.ndarray
    xy_m: np.ndarray
    pins: tuple = ()


def nearest_alignment(traj_xy_m: np.ndarray, rp: Any) -> NearestAlignment:
    """Nearest route point per frame, in chunks so memory stays small for long drives."""
    idx = np.empty(len(traj_xy_m), np.int64)
    for a in range(0, len(traj_xy_m), 2048):
        d = np.linalg.norm(traj_xy_m[a:a + 2048, None, :] - rp.xy_m[None], axis=2)
        idx[a:a + 2048] = np.argmin(d, axis=1)
    return NearestAlignment(idx, rp.s_m[idx], rp.heading_rad[idx], rp.xy_m[idx])


def load_alignment(session: Session) -> tuple[Any, int | None]:
    """(alignment, revision) from the session's store (computed and saved if missing);
    without the route stage: the nearest-point stand-in and revision None."""
    if _route is not None and hasattr(_route, "load_alignment"):
        return _route.load_alignment(session.folder)
    if _route is not None and hasattr(_route, "align_session"):
        return _route.align_session(session), None
    return nearest_alignment(session.pose_at_frames()[:, :2], route_geometry(session)), None


def can_edit_alignment() -> bool:
    """Whether the editor can pin and re-solve (needs the route stage's Aligner)."""
    return _route is not None and all(hasattr(_route, n) for n in ("session_aligner", "Pin"))


def can_save_alignment() -> bool:
    return _route is not None and all(hasattr(_route, n) for n in ("save_alignment", "AlignmentConflict"))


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
def make_renderer(session: Session, alignment: Any) -> Any | None:
    """The route stage's InstructionRenderer for a session (kept per opened session)."""
    if _route is not None and hasattr(_route, "InstructionRenderer"):
        return _route.InstructionRenderer.for_session(session, getattr(alignment, "settings", None))
    return None


def instruction_image(session: Session, alignment: Any, rp: Any, frame: int, gps_xy_m: np.ndarray,
                      offset_m_rad: tuple[float, float, float], fake: str | None,
                      renderer: Any = None) -> tuple[np.ndarray, np.ndarray, float]:
    """The instruction as the model sees it: ((S, S, 3) uint8 RGB, centre xy (2,) metres,
    heading radians). Centred on the GPS position plus ``offset_m_rad`` = (lateral m,
    longitudinal m, yaw rad), turned to the aligned route heading."""
    lat, lon, yaw = offset_m_rad
    if _route is not None and hasattr(_route, "frame_instruction"):
        off = _route.Offset(lat, lon, yaw)
        inst = _route.frame_instruction(session, alignment, frame, source="gps", offset=off, fake=fake,
                                        renderer=renderer)
        return inst.image, np.asarray(inst.center_xy_m, np.float64), float(inst.heading_rad)
    heading = float(alignment.heading_rad[frame]) + yaw
    c, s = np.cos(heading), np.sin(heading)
    centre = np.asarray(gps_xy_m, np.float64) + lon * np.array([c, s]) + lat * np.array([-s, c])
    return _standin_instruction(session, rp, centre, heading, fake, 128, 40.0), centre, heading


def _standin_instruction(session: Session, rp: Any, center_xy_m: np.ndarray, heading_rad: float, fake: str | None,
                         size_px: int, extent_m: float) -> np.ndarray:
    """Map crop centred on ``center_xy_m``, heading up, route in red (fakes: a drawn arrow)."""
    georef = session.manifest.georef
    mpp = extent_m / size_px
    c, s = np.cos(heading_rad), np.sin(heading_rad)
    # output pixel (a, b) -> world: forward = (size/2 - b) * mpp, left = (size/2 - a) * mpp
    fwd = np.array([c, s]) * mpp
    left = np.array([-s, c]) * mpp
    h = size_px / 2
    # world of output pixels (0,0), (1,0), (0,1)
    w00 = center_xy_m + h * fwd + h * left
    w10 = w00 - left
    w01 = w00 - fwd
    px = georef.world_to_px(np.stack([w00, w10, w01]))
    A = np.stack([px[1] - px[0], px[2] - px[0], px[0]], 1)  # map_px = A @ [a, b, 1]
    out = cv2.warpAffine(session.map_image, A, (size_px, size_px), flags=cv2.WARP_INVERSE_MAP | cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=(240, 240, 240))
    if fake is None:
        rel = rp.xy_m - center_xy_m
        ab = np.stack([h - rel @ np.array([-s, c]) / mpp, h - rel @ np.array([c, s]) / mpp], 1)
        cv2.polylines(out, [np.round(ab).astype(np.int32)], False, (220, 30, 30), 3)
    else:
        end = {"straight": (h, 4.0), "left": (4.0, h * 0.8), "right": (size_px - 4.0, h * 0.8)}[fake]
        pts = np.array([[h, size_px - 1], [h, h], end], np.int32)
        cv2.polylines(out, [pts], False, (220, 30, 30), 3)
    return out


# -- prediction ------------------------------------------------------------------------
class Predictors:
    """Loaded path predictors by variant, shared by every page (loaded once, thread-safe)."""

    def __init__(self) -> None:
        self._loaded: dict[str, Any] = {}
        self._geometric: dict[tuple, np.ndarray] = {}  # the stand-in's band per (camera, direction)

    def variants(self) -> list[str]:
        if _model is not None and hasattr(_model, "shipped_weights"):
            out = []
            for v in getattr(_model, "SHIPPED", getattr(_model, "VARIANTS", ())):
                try:
                    if Path(_model.shipped_weights(v)).is_file():
                        out.append(v)
                except Exception:  # noqa: BLE001 - a variant without weights is just not offered
                    continue
            return out + ["geometric"]  # the geometric baseline stays available beside the models
        return ["geometric"]

    def default(self) -> str:
        vs = self.variants()
        d = getattr(_model, "DEFAULT_VARIANT", None) if _model is not None else None
        return d if d in vs else vs[0]

    def get(self, variant: str) -> Any | None:
        """The predictor of ``variant``, or None for the geometric stand-in."""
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


def pixel_ground(calibration: Calibration) -> Any | None:
    """Each pixel's flat-ground point (``navviz.labels.pixel_ground_xy``), made once per camera."""
    if _labels is not None and hasattr(_labels, "pixel_ground_xy"):
        return _labels.pixel_ground_xy(calibration)
    return None


def band_mask(centre_vehicle_xy_m: np.ndarray, width_m: float, calibration: Calibration,
              max_distance_m: float = 30.0, ground: Any | None = None) -> np.ndarray:
    """(H, W) bool: a ground band along a vehicle-frame centre line projected into the image."""
    if _labels is not None and hasattr(_labels, "footprint_mask"):
        return _labels.footprint_mask(centre_vehicle_xy_m, width_m, calibration, max_distance_m, pixel_ground=ground)
    h, w = calibration.image_hw
    mask = np.zeros((h, w), np.uint8)
    c = centre_vehicle_xy_m[np.linalg.norm(centre_vehicle_xy_m, axis=1) <= max_distance_m]
    if len(c) < 2:
        return mask.astype(bool)
    T_cam_vehicle = np.linalg.inv(calibration.T_vehicle_camera)
    for a, b in zip(c[:-1], c[1:], strict=True):
        d = (b - a) / max(np.linalg.norm(b - a), 1e-9)
        nrm = np.array([-d[1], d[0]]) * width_m / 2
        quad = np.array([a + nrm, b + nrm, b - nrm, a - nrm])
        pc = transform_points(T_cam_vehicle, np.c_[quad, np.zeros(4)])
        if np.any(pc[:, 2] < 0.5):
            continue
        uv, _ = project_points(calibration.K, pc)
        cv2.fillConvexPoly(mask, np.round(uv).astype(np.int32), 1)
    return mask.astype(bool)


def predict_paths(predictors: Predictors, variant: str, images: list[np.ndarray], instructions: list[np.ndarray],
                  directions: list[str], calibration: Calibration, ground: Any | None = None) -> list[np.ndarray]:
    """(H, W) float32 path probabilities, one per (image, instruction); the geometric
    stand-in is a 3 m band along the instructed direction (the same for every frame)."""
    predictor = predictors.get(variant)
    if predictor is not None:
        if len(images) == 1:
            return [predictor.predict(images[0], instructions[0])]
        return list(predictor.predict_batch(np.stack(images), np.stack(instructions)))
    out = []
    for d in directions:
        key = (id(calibration), d)
        if key not in predictors._geometric:
            predictors._geometric[key] = band_mask(arc_centreline(d), 3.0, calibration, ground=ground).astype(np.float32)
        out.append(predictors._geometric[key])
    return out


# -- weak label, cost map --------------------------------------------------------------
def weak_path_mask(session: Session, frame: int) -> np.ndarray | None:
    """The real path mask (H, W) bool of a frame, or None without navviz.labels."""
    if _labels is not None and hasattr(_labels, "weak_label"):
        return _labels.weak_label(session, frame).path_mask
    return None


def costmap_tools(calibration: Calibration) -> tuple[Any, Any] | None:
    """(CostMapBuilder, planner Lattice) made once per camera, or None without navviz.costmap."""
    if _costmap is None or not hasattr(_costmap, "CostMapBuilder"):
        return None
    builder = _costmap.CostMapBuilder(calibration)
    return builder, _costmap.build_lattice(_costmap.PlannerConfig(), builder.config.grid)


def cost_map(path_prob: np.ndarray, session: Session, frame: int, tools: tuple[Any, Any] | None) -> Any | None:
    """The frame's cost map (navviz.costmap.CostMap), or None without navviz.costmap."""
    if tools is None:
        return None
    return tools[0].build(path_prob, session.laser(frame))


def plan(cm: Any, direction: str | None, tools: tuple[Any, Any] | None) -> np.ndarray | None:
    """(n, 2) vehicle-frame planned path on a cost map, or None."""
    if cm is None or tools is None:
        return None
    return np.asarray(_costmap.plan_path(cm, direction, lattice=tools[1]).xy_vehicle_m)


def trajectory_nll(cm: Any, xy_vehicle_m: np.ndarray) -> float:
    """NLL of the human's future trajectory on the cost map (NaN without one)."""
    if cm is None or len(xy_vehicle_m) < 2 or _costmap is None or not hasattr(_costmap, "trajectory_nll"):
        return float("nan")
    return float(_costmap.trajectory_nll(cm, xy_vehicle_m))


def cost_map_cells(cm: Any, height_m_per_cost: float = 0.15) -> tuple[np.ndarray, np.ndarray] | None:
    """The cost map as a coloured height field of cells: ((n, 3) float32 vehicle-frame cell
    centres at z = cost * scale, (n, 3) uint8 colours of the cost-map stage), or None."""
    if cm is None or _costmap is None:
        return None
    from navviz.costmap.export import cell_colours

    x, y = cm.grid.centres()
    xx, yy = np.meshgrid(x, y, indexing="ij")
    z = np.minimum(cm.cost, 8.0) * height_m_per_cost
    pts = np.stack([xx, yy, z], -1).reshape(-1, 3).astype(np.float32)
    return pts, cell_colours(cm).reshape(-1, 3)
