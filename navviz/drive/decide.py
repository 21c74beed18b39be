"""The per-step work of the closed loop, behind one call: ``Decider.decide(view)``.

instruction (cropped at the position estimate, turned to the route heading there) ->
path probability (a shipped model; or a baseline: the route placed by the pose estimate
(``geometric``), the true lane path at the precise pose (``oracle``), no information (``blank``))
-> cost map (path + laser obstacles) -> the planner's path. Every stage is the core's own
function (``navviz.route``, ``navviz.model``, ``navviz.labels``, ``navviz.costmap``); this
module only wires them, so it can move onto the one per-frame pipeline when that lands.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navviz import model as _model
from navviz.costmap import CostMap, CostMapBuilder, PlannedPath, PlannerConfig, build_lattice, plan_path
from navviz.drive.config import BASELINES, DriveError
from navviz.labels import LabelConfig, footprint_mask, pixel_ground_xy
from navviz.labels.geometric import route_in_vehicle
from navviz.route.instruction import InstructionRenderer
from navviz.session import Calibration, LaserScan


def check_model(name: str) -> None:
    """DriveError unless ``name`` is a shipped model whose weights are present, or a baseline."""
    if name in BASELINES:
        return
    if name not in _model.SHIPPED:
        raise DriveError(f"--model {name!r} is not a shipped model; choose one of "
                         f"{', '.join((*_model.SHIPPED, *BASELINES))}")
    _model.shipped_weights(name)  # raises CheckpointError naming the missing file


@dataclass(frozen=True)
class StepView:
    """What the vehicle hands the planner at one step. ``center_xy_m (2,)`` where it thinks it
    is (GPS estimate, or the precise pose), ``route_s_m`` its progress estimate on the drawn
    route and ``heading_rad`` the route heading there; ``yaw_rad`` its own heading (compass);
    ``truth_pose (3,)`` and ``truth_s_m`` on the lane path are read by ``oracle`` only."""

    image: np.ndarray
    scan: LaserScan
    center_xy_m: np.ndarray
    heading_rad: float
    route_s_m: float
    yaw_rad: float
    truth_pose: np.ndarray
    truth_s_m: float


@dataclass(frozen=True)
class Decision:
    """One step's result: ``instruction (S, S, 3) uint8`` (None for the baselines),
    ``path_prob (H, W) float32``, the cost map and the planner's path (vehicle frame)."""

    instruction: np.ndarray | None
    path_prob: np.ndarray
    cost_map: CostMap
    plan: PlannedPath


class Decider:
    """Holds what is made once per run (predictor, cost-map builder, planner lattice)."""

    def __init__(self, model: str, calibration: Calibration, renderer: InstructionRenderer,
                 lane_xy_m: np.ndarray, planner: PlannerConfig | None = None) -> None:
        check_model(model)
        self.model, self.calibration, self.renderer = model, calibration, renderer
        self.lane_xy_m = lane_xy_m  # the true lane path (oracle)
        self.predictor = None if model in BASELINES else _model.Predictor.load(_model.shipped_weights(model))
        self.builder = CostMapBuilder(calibration)
        self.planner = planner or PlannerConfig()
        self.lattice = build_lattice(self.planner, self.builder.config.grid)
        self.width_m = LabelConfig().vehicle_width_m
        self.max_distance_m = LabelConfig().max_distance_m
        self.pixel_ground = pixel_ground_xy(calibration)  # each pixel's ground point, once per camera

    def route_band(self, route_xy_m: np.ndarray, pose_xy_yaw: np.ndarray, near_s_m: float) -> np.ndarray:
        """(H, W) float32: a route placed by a pose and swept to the vehicle width (the geometric
        baseline of ``navviz.labels.geometric``, with this camera's ground points kept)."""
        centre = route_in_vehicle(route_xy_m, pose_xy_yaw, self.max_distance_m, near_s_m)
        return footprint_mask(centre, self.width_m, self.calibration, self.max_distance_m,
                              pixel_ground=self.pixel_ground).astype(np.float32)

    def path_prob(self, view: StepView) -> tuple[np.ndarray | None, np.ndarray]:
        """(instruction or None, (H, W) float32 path probability) of the step."""
        hw = tuple(self.calibration.image_hw)
        if self.model == "blank":  # no information: every seen cell as likely as an unseen one
            return None, np.full(hw, self.builder.config.p_unknown, np.float32)
        if self.model == "oracle":
            return None, self.route_band(self.lane_xy_m, view.truth_pose, view.truth_s_m)
        if self.model == "geometric":
            pose = np.array([*view.center_xy_m, view.yaw_rad])
            return None, self.route_band(self.renderer.route.xy_m, pose, view.route_s_m)
        inst = self.renderer.render(view.center_xy_m, view.heading_rad, view.route_s_m).image
        assert self.predictor is not None  # every model that is not a baseline has one
        return inst, self.predictor.predict(view.image, inst)

    def decide(self, view: StepView) -> Decision:
        """instruction -> path -> cost map -> planned path, for one step."""
        inst, prob = self.path_prob(view)
        cm = self.builder.build(prob, view.scan)
        return Decision(inst, prob, cm, plan_path(cm, None, self.planner, self.lattice))
