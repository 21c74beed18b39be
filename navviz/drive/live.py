"""The closed loop's frames as a session, so the one per-frame pipeline runs them.

``LiveSession`` is the session of a run while it is driven: in memory, one frame per control
step, read by ``navviz.frame.run_frame`` like a session on disk. ``live_stages`` gives the
``FrameStages`` over it; per step the loop appends the frame (``LiveStages.add``) and asks
``run_frame`` for the instruction, the path, the cost map and the planner's path.

What the live session holds, and what it means there:

- frames: the camera image and laser scan of each step (only the last ``KEEP_FRAMES`` are kept:
  a 10-minute run would not fit in memory otherwise);
- poses: the precise poses so far (the oracle and the metrics read them, the vehicle never);
- GPS: the fixes so far (``gps_stamp_s``, ``gps_enu_m``: the ``gps_only`` condition's track);
- ``gps_at_frames``: the vehicle's position estimate at each frame (the last fix advanced by
  odometry), not an interpolation: no later fix exists yet;
- the alignment: the online progress estimate along the drawn route (``s_m``) and the heading
  the instruction is turned to (``heading_rad``: ``DriveConfig.heading``), in place of the DTW
  alignment of a whole logged drive.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from navviz.costmap import CostMapBuilder, CostMapConfig, PlannerConfig
from navviz.frame import FrameCache, FrameStages, Predictors
from navviz.route import Alignment, InstructionConfig, InstructionRenderer, RoutePoints
from navviz.session import Calibration, Georef, LaserScan, Session
from navviz.session.layout import DrawnRoute
from navviz.session.manifest import Counts, Manifest, Provenance

KEEP_FRAMES = 8  # camera images and scans kept (run_frame reads the newest; its cache keeps its own)


class LiveSession(Session):
    """A session growing in memory, one frame per control step (see the module docstring)."""

    def __init__(self, name: str, calibration: Calibration, georef: Georef, map_rgb: np.ndarray, route: DrawnRoute,
                 rates_hz: dict[str, float], capacity: int) -> None:
        # nothing is read from disk: Session.__init__ (which memory-maps a folder) is not called
        self.folder = Path(f"<closed loop {name}>")
        self.manifest = Manifest(name, Provenance("simulator", "navviz.drive"), calibration, georef,
                                 Counts(1, 1, 1, 0), dict(rates_hz))
        self.__dict__["map_image"] = map_rgb  # the cached properties of a session on disk
        self.__dict__["route"] = route
        self.truth_route_s_m = None
        self.capacity, self._n = capacity, 0
        self._stamp_s = np.zeros(capacity)
        self.pose_buffer = np.zeros((capacity, 4))  # (capacity, 4) precise x, y, z, yaw at each frame
        self.estimate_buffer = np.zeros((capacity, 2))  # (capacity, 2) position estimate at each frame
        self._frames: dict[int, tuple[np.ndarray, LaserScan]] = {}
        self._fix_t: list[float] = []
        self._fix_xy: list[np.ndarray] = []
        self._views()
        self.add_fixes()

    def _views(self) -> None:
        n = self._n
        self.frame_stamp_s = self.pose_stamp_s = self._stamp_s[:n]
        self.poses_xyz_yaw = self.pose_buffer[:n]

    def add_fixes(self, t_s: float | None = None, xy_m: np.ndarray | None = None) -> None:
        """Append a GPS fix (none: just make the arrays)."""
        if t_s is not None and xy_m is not None:
            self._fix_t.append(float(t_s))
            self._fix_xy.append(np.asarray(xy_m, np.float64))
        self.gps_stamp_s = np.asarray(self._fix_t, np.float64)
        self.gps_enu_m = np.asarray(self._fix_xy, np.float64).reshape(-1, 2)
        self.gps_lat_lon = np.zeros_like(self.gps_enu_m)

    def add_frame(self, t_s: float, image: np.ndarray, scan: LaserScan, pose_xyzyaw: np.ndarray,
                  estimate_xy_m: np.ndarray) -> int:
        """Append one control step's frame; returns its index."""
        i = self._n
        if i >= self.capacity:
            raise IndexError(f"{self.folder}: more than {self.capacity} frames")
        self._stamp_s[i], self.pose_buffer[i], self.estimate_buffer[i] = t_s, pose_xyzyaw, estimate_xy_m
        self._frames[i] = (image, scan)
        self._frames.pop(i - KEEP_FRAMES, None)
        self._n = i + 1
        self._views()
        return i

    @property
    def num_frames(self) -> int:
        return self._n

    def _kept(self, i: int) -> tuple[np.ndarray, LaserScan]:
        self._check_index(i)
        if i not in self._frames:
            raise IndexError(f"{self.folder}: frame {i} is no longer kept (the last {KEEP_FRAMES} are)")
        return self._frames[i]

    def image(self, i: int) -> np.ndarray:
        return self._kept(i)[0]

    def laser(self, i: int) -> LaserScan:
        return self._kept(i)[1]

    def truth_classes(self, i: int) -> np.ndarray | None:
        return None

    def pose_at_frames(self, frames: np.ndarray | None = None) -> np.ndarray:
        p = self.pose_buffer[:self._n]
        return p.copy() if frames is None else p[np.asarray(frames)]

    def gps_at_frames(self, frames: np.ndarray | None = None) -> np.ndarray:
        e = self.estimate_buffer[:self._n]
        return e.copy() if frames is None else e[np.asarray(frames)]


@dataclass
class LiveStages:
    """The live session, its ``FrameStages`` and the per-frame arrays the loop fills: the
    progress estimate (the alignment's ``s_m``), the heading the instruction is turned to (its
    ``heading_rad``: the compass, or the route's at the estimate) and the true progress on the
    lane path (the oracle's route position)."""

    session: LiveSession
    stages: FrameStages
    truth_s_m: np.ndarray  # (capacity,) arc length on the lane path at each frame

    def add(self, t_s: float, image: np.ndarray, scan: LaserScan, pose_xyyaw: np.ndarray, estimate_xy_m: np.ndarray,
            route_s_m: float, heading_rad: float, truth_s_m: float) -> int:
        """Append one step's frame and what the vehicle (and the truth) says of it; its index."""
        x, y, yaw = (float(v) for v in pose_xyyaw)
        i = self.session.add_frame(t_s, image, scan, np.array([x, y, 0.0, yaw]), estimate_xy_m)
        a = self.stages.alignment
        a.s_m[i], a.heading_rad[i], self.truth_s_m[i] = route_s_m, heading_rad, truth_s_m
        return i


def live_stages(session: LiveSession, route: RoutePoints, instruction: InstructionConfig,
                predictors: Predictors, lane_xy_m: np.ndarray | None = None,
                costmap: CostMapConfig | None = None, planner: PlannerConfig | None = None) -> LiveStages:
    """``FrameStages`` over ``session``: the drawn ``route``'s points, instructions of the given
    style, the cost map of ``costmap`` (default: the evaluation's) and the planner of ``planner``
    (default: the web tool's); ``lane_xy_m`` (the true lane path) is the route the geometric
    predictor places when given (the oracle), else the drawn route."""
    n = session.capacity
    alignment = Alignment(np.zeros(n, np.int64), np.zeros(n), np.zeros(n), np.zeros((n, 2)))
    renderer = InstructionRenderer(session.map_image, session.manifest.georef, route, instruction)
    truth_s = np.zeros(n)
    builder = CostMapBuilder(session.manifest.calibration, costmap or CostMapConfig())
    stages = FrameStages(session, alignment, route, renderer, builder,
                         predictors, pose_xyzyaw=session.pose_buffer, gps_xy_m=session.estimate_buffer,
                         cache=FrameCache(capacity=4), planner=planner or PlannerConfig(),
                         geometric_route=None if lane_xy_m is None else (np.asarray(lane_xy_m, float), truth_s))
    return LiveStages(session, stages, truth_s)
