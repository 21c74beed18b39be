"""The closed loop: simulator step -> GPS -> progress estimate -> instruction -> model ->
cost map -> planner -> controller -> the vehicle moves; the traffic reacts; repeat.

``run_drive(config, out)`` drives one route and returns a ``DriveResult`` (status, score,
step records); with ``out`` the run is written as a session (``navviz.drive.record``). A
safety driver intervenes (puts the vehicle back on the route ``RESET_AHEAD_M`` further on,
stopped) when it is more than ``lost_m`` off the route (a wrong turn near a junction),
off the road for ``off_road_reset_s`` or stuck for ``stuck_s``. A run that cannot go on
(the vehicle leaves the map, a stage fails) keeps what it drove: the session is finished,
the result marked partial with its status.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import torch

from navviz.costmap import CostMapConfig, PlannerConfig
from navviz.drive.config import DriveConfig, DriveError
from navviz.drive.control import ControlConfig, command, move
from navviz.drive.decide import check_model, drive_probe
from navviz.drive.live import LiveSession, LiveStages, live_stages
from navviz.drive.localization import ProgressTracker, run_compass, run_gps
from navviz.drive.record import RunRecorder
from navviz.drive.routes import plan_route, road_graph
from navviz.drive.score import DriveScore, StepTruth, contacts, footprint, left_of_centre, score_trace
from navviz.drive.world import Sensed, SimWorld
from navviz.frame import FrameProducts, Predictors, run_frame
from navviz.route.align import AlignSettings
from navviz.route.instruction import InstructionConfig
from navviz.route.points import route_points
from navviz.session import classes as C
from navviz.sim.boxes import Boxes
from navviz.sim.world import build_world

RESET_AHEAD_M = 15.0
JUNCTION_NEAR_M = 22.0  # a vehicle lost this close to a junction of the route took a wrong turn


@dataclass(frozen=True)
class DriveResult:
    """A run: ``status`` ("completed", "timeout", "left_map", "error: ..."), ``partial`` (the run
    stopped before its end or time limit), the score, the step records, the session folder
    (None when not written), the events, and the wall time."""

    config: DriveConfig
    status: str
    partial: bool
    score: DriveScore
    steps: list[StepTruth]
    folder: Path | None
    events: list[dict] = field(default_factory=list)
    wall_s: float = 0.0

    def summary(self) -> dict:
        return {"config": self.config.to_dict(), "status": self.status, "partial": self.partial,
                "score": self.score.to_dict(), "events": self.events, "wall_s": self.wall_s}


@dataclass
class _Vehicle:
    """The true state of the ego and the safety driver's counters."""

    xy_m: np.ndarray
    yaw_rad: float
    v_mps: float
    s_m: float
    off_road_s: float = 0.0
    slow_s: float = 0.0


class ClosedLoop:
    """One run's parts: the world, localization, the run's live session and its stages (the
    per-frame pipeline), the controller. ``last`` holds the latest step's ``FrameProducts``."""

    def __init__(self, config: DriveConfig, predictors: Predictors | None = None) -> None:
        check_model(config.model, config.weights)  # before the world is built: a wrong name or route fails at once
        self.path = plan_route(road_graph(config.world_seed, config.layout), config.route, config.world_seed)
        world = build_world(config.world_seed, config.layout)
        if self.path.length_m - config.end_margin_m <= config.start_m + 5.0:
            raise DriveError(f"route {config.route!r} is too short to drive ({self.path.length_m:.0f} m)")
        self.config = config
        self.sim = SimWorld(config, self.path, world)
        rp = route_points(self.sim.drawing.route, self.sim.georef, AlignSettings().spacing_m)
        self.live: LiveStages = live_stages(
            LiveSession(f"w{config.world_seed}", self.sim.calibration, self.sim.georef, self.sim.map_rgb,
                        self.sim.drawing.route, {"camera": config.rate_hz, "laser": config.rate_hz,
                                                 "gps": config.gps_rate_hz, "pose": config.rate_hz},
                        int(round(config.max_s * config.rate_hz)) + 1),
            rp, InstructionConfig(style=config.style), predictors or Predictors(),
            self.path.xy_m if config.model == "oracle" else None, CostMapConfig(p_unknown=config.unseen_p),
            PlannerConfig(stop_cost_per_m=config.stop_cost_per_m))
        self.probe = drive_probe(config)
        self.last: FrameProducts | None = None
        self.gps = run_gps(config)
        self.compass = run_compass(config)
        self.tracker = ProgressTracker(rp)
        self.control = ControlConfig(cruise_mps=config.cruise_mps)
        xy, yaw = self.path.at(config.start_m)
        self.ego = _Vehicle(np.asarray(xy, float), float(yaw), 0.0, config.start_m)
        self.junction_s = np.array([j.s_m for j in self.path.junctions])
        nodes = np.array(list(world.graph.nodes.values()))
        self.node_xy = nodes

    def truth(self, t_s: float) -> StepTruth:
        """The benchmark's view of the current step (from the simulator, never given to the vehicle)."""
        e, sim = self.ego, self.sim
        s, lateral = sim.progress_s_m(e.xy_m, e.s_m)
        e.s_m = s
        foot = footprint(e.xy_m, e.yaw_rad)
        off = bool(np.any(~np.isin(sim.world.class_at(foot), C.DRIVABLE)))
        boxes = Boxes.concat([sim.world.static, sim.moving()])
        in_junction = bool(np.min(np.linalg.norm(self.node_xy - e.xy_m, axis=1)) < 12.0)
        return StepTruth(t_s, (float(e.xy_m[0]), float(e.xy_m[1])), e.yaw_rad, e.v_mps, s, lateral, off,
                         left_of_centre(lateral, in_junction), frozenset(contacts(foot, boxes)))

    def intervention(self, st: StepTruth) -> str | None:
        """Why the safety driver takes over now, or None."""
        c, e = self.config, self.ego
        if abs(st.lateral_m) > c.lost_m:
            near = len(self.junction_s) and np.min(np.abs(self.junction_s - st.s_m)) < JUNCTION_NEAR_M
            return "wrong_turn" if near else "lost"
        if e.off_road_s >= c.off_road_reset_s:
            return "off_road"
        if e.slow_s >= c.stuck_s:
            return "stuck"
        return None

    def reset(self) -> None:
        """Put the vehicle back on its lane path ``RESET_AHEAD_M`` further on, stopped; the
        progress estimate advances by what the safety driver drove (odometry)."""
        e = self.ego
        s_new = min(e.s_m + RESET_AHEAD_M, self.sim.end_s_m)
        xy, yaw = self.path.at(s_new)
        self.tracker.predict(s_new - e.s_m)
        e.xy_m, e.yaw_rad, e.v_mps, e.s_m, e.off_road_s, e.slow_s = np.asarray(xy, float), float(yaw), 0.0, s_new, 0.0, 0.0

    def on_map(self) -> bool:
        w = self.sim.world
        h, wd = w.ground_class.shape
        x, y = (self.ego.xy_m - np.array(w.x0_y0)) / w.res_m
        return bool(0 <= x < wd and 0 <= y < h)

    def localize(self, t_s: float, first: bool, recorder: RunRecorder | None) -> None:
        """GPS fix (or the precise pose) into the progress tracker."""
        fix = self.gps.fix(t_s, self.ego.xy_m)
        if fix is not None:
            self.live.session.add_fixes(t_s, fix)
            if recorder is not None:
                recorder.add_fix(t_s, fix)
        if self.config.localization == "pose":
            fix = self.ego.xy_m.copy()
        if fix is None:
            return
        if first:
            self.tracker.reset(fix)
        else:
            self.tracker.correct(fix)

    def decide(self, i: int, sensed: Sensed) -> FrameProducts:
        """The step's frame into the live session, then through the one per-frame pipeline:
        instruction (centred on the position estimate, turned to the compass or the route's
        heading at the progress estimate: ``DriveConfig.heading``) -> path -> cost map -> the
        planner's path. ``i`` is the control step."""
        e, tr = self.ego, self.tracker
        assert tr.position_xy_m is not None  # localize() ran first
        heading = tr.heading_rad if self.config.heading == "route" else self.compass.heading(i, e.yaw_rad)
        frame = self.live.add(i * self.config.dt_s, sensed.image, sensed.scan, np.array([*e.xy_m, e.yaw_rad]),
                              tr.position_xy_m, tr.s_m, heading, e.s_m)
        self.last = run_frame(self.live.stages, frame, self.probe)
        return self.last

    def step(self, i: int, recorder: RunRecorder | None) -> StepTruth:
        """One control step: sense, localize, decide, record; then move (or intervene)."""
        c, e = self.config, self.ego
        t = i * c.dt_s
        self.localize(t, i == 0, recorder)
        sensed = self.sim.sense(e.xy_m, e.yaw_rad)
        decision = self.decide(i, sensed)
        assert decision.plan is not None  # run_frame plans by default
        cmd = command(decision.plan, e.v_mps, self.control)
        st = self.truth(t)
        if recorder is not None:
            assert self.tracker.position_xy_m is not None
            recorder.add_step(i, t, (e.xy_m[0], e.xy_m[1], e.yaw_rad), sensed, self.tracker.position_xy_m,
                              self.tracker.s_m, float(self.sim.drawing.drawn_s_of(np.asarray(st.s_m))), decision, cmd)
        e.off_road_s = e.off_road_s + c.dt_s if st.off_road else 0.0
        e.slow_s = e.slow_s + c.dt_s if e.v_mps < 0.3 else 0.0
        why = self.intervention(st) if c.interventions else None
        if why is not None:
            st = replace(st, reset=why)
            self.reset()
        else:
            xy, yaw, v = move(e.xy_m, e.yaw_rad, e.v_mps, cmd, c.dt_s, self.control)
            self.tracker.predict(float(np.linalg.norm(xy - e.xy_m)))
            e.xy_m, e.yaw_rad, e.v_mps = xy, yaw, v
        self.sim.place(e.xy_m, e.yaw_rad, e.v_mps, e.s_m)
        self.sim.step(c.dt_s)
        return st


def _events(steps: list[StepTruth]) -> list[dict]:
    from navviz.drive.score import collision_onsets

    out = [{"step": i, "t_s": st.t_s, "kind": "intervention", "reason": st.reset, "s_m": st.s_m}
           for i, st in enumerate(steps) if st.reset]
    out += [{"step": i, "t_s": steps[i].t_s, "kind": "collision", "with": kind, "instance": inst}
            for i, kind, inst in collision_onsets(steps)]
    return sorted(out, key=lambda ev: ev["step"])


def one_thread() -> None:
    """One thread for torch and numba: runs go one per core (parallel runs scale, a 64x128 forward
    gains nothing from more), and numba's parallel renderer would otherwise reset OpenMP to every
    core, so that each forward ran on threads spin-waiting for a busy core (measured: 127 ms of CPU
    per forward on two threads against 18.5 ms on one, at a load average of 12 on 2 cores)."""
    import numba

    numba.set_num_threads(1)
    torch.set_num_threads(1)


def run_drive(config: DriveConfig, out: Path | str | None = None, overwrite: bool = False,
              progress: bool = False) -> DriveResult:
    """Drive ``config.route`` in closed loop until its end, ``max_s``, or a failure."""
    t0 = time.perf_counter()
    one_thread()
    loop = ClosedLoop(config)
    recorder = RunRecorder(Path(out), loop.sim, config, overwrite) if out is not None else None
    steps: list[StepTruth] = []
    status = "timeout"
    n = int(round(config.max_s * config.rate_hz))
    try:
        for i in range(n):
            steps.append(loop.step(i, recorder))
            if steps[-1].s_m >= loop.sim.end_s_m:
                status = "completed"
                break
            if not loop.on_map():
                status = "left_map"
                break
            if progress and i % 100 == 0:
                print(f"  step {i}: s {steps[-1].s_m:.0f} / {loop.sim.end_s_m:.0f} m", flush=True)
    except Exception as exc:  # keep the partial run, say what stopped it
        status = f"error: {type(exc).__name__}: {exc}"
    score = score_trace(steps, config.start_m, loop.sim.end_s_m, config.dt_s)
    result = DriveResult(config, status, status not in ("completed", "timeout"), score, steps,
                         None if out is None else Path(out), _events(steps), time.perf_counter() - t0)
    if recorder is not None:
        recorder.finish(result.summary())
    return result
