"""A closed-loop run written as a normal session (``navviz.session.SessionWriter``), plus
what the vehicle decided, so the web tool replays it and ``export-rrd`` logs it::

    sessions/<name>/                 the session (manifest, camera, laser, poses, GPS, map, route)
      drive/summary.json             config, status ("completed", "timeout", "left_map", "error: ..."),
                                     partial (bool), score (navviz.drive.score.DriveScore), events
      drive/step_stamp_s.npy         (T,) float64 control steps (poses/ has the same stamps)
      drive/step_frame.npy           (T,) int64 the session frame written at each step (-1: none)
      drive/estimate_xy_m.npy        (T, 2) float64 where the vehicle thought it was (instruction centre)
      drive/route_s_m.npy            (T,) float64 its progress estimate on the drawn route
      drive/command.npy              (T, 2) float64 commanded speed m/s, curvature 1/m (left +)
      drive/plan_vehicle_m.npy       (T, P, 2) float32 the planner's path, vehicle frame, NaN-padded
      drive/plan_info.npy            (T, 3) float64 plan cost, stop distance m (NaN: none), clear (0/1)

Events are the interventions and collisions, each ``{"step", "t_s", "kind", ...}``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from navviz.drive.config import DriveConfig
from navviz.drive.control import Command
from navviz.drive.world import Sensed, SimWorld
from navviz.frame import FrameProducts
from navviz.session import Provenance, SessionWriter, atomic_write_bytes
from navviz.session.writer import save_npy
from navviz.sim.gps import enu_to_lat_lon

DRIVE_DIR = "drive"
SUMMARY = "drive/summary.json"
PLAN_POINTS = 128


class RunRecorder:
    """Streams a run into a session folder; ``finish`` writes the rest, even after a failure."""

    def __init__(self, folder: Path, sim: SimWorld, config: DriveConfig, overwrite: bool = False) -> None:
        self.folder, self.sim, self.config = Path(folder), sim, config
        self.writer = SessionWriter(self.folder, overwrite=overwrite)
        self.stamps: list[float] = []
        self.poses: list[tuple[float, float, float, float]] = []
        self.gps_t: list[float] = []
        self.gps_xy: list[np.ndarray] = []
        self.frame_of_step: list[int] = []
        self.estimate: list[np.ndarray] = []
        self.route_s: list[float] = []
        self.commands: list[tuple[float, float]] = []
        self.plans: list[np.ndarray] = []
        self.plan_info: list[tuple[float, float, float]] = []

    def add_fix(self, t_s: float, fix_xy_m: np.ndarray) -> None:
        self.gps_t.append(t_s)
        self.gps_xy.append(np.asarray(fix_xy_m, float))

    def add_step(self, step: int, t_s: float, pose: tuple[float, float, float], sensed: Sensed,
                 estimate_xy_m: np.ndarray, route_s_m: float, truth_drawn_s_m: float, decision: FrameProducts,
                 cmd: Command) -> None:
        """One control step: its pose, what the vehicle saw (every ``write_every``-th step a
        session frame) and decided."""
        stamp = 1.7e9 + t_s
        self.stamps.append(stamp)
        self.poses.append((pose[0], pose[1], 0.0, pose[2]))
        if step % self.config.write_every == 0:
            self.frame_of_step.append(self.writer.frames)
            self.writer.add_frame(stamp, sensed.image, sensed.scan, truth_classes=sensed.classes,
                                  truth_route_s_m=truth_drawn_s_m)
        else:
            self.frame_of_step.append(-1)
        self.estimate.append(np.asarray(estimate_xy_m, float))
        self.route_s.append(route_s_m)
        self.commands.append((cmd.v_mps, cmd.curvature_1pm))
        p = decision.plan
        assert p is not None  # the closed loop always plans
        plan = np.full((PLAN_POINTS, 2), np.nan, np.float32)
        xy = p.xy_vehicle_m[:PLAN_POINTS]
        plan[:len(xy)] = xy
        self.plans.append(plan)
        self.plan_info.append((p.cost, np.nan if p.stop_m is None else p.stop_m, float(p.clear)))

    def finish(self, summary: dict) -> None:
        """Close the session (manifest last) and write the drive streams and the summary."""
        sim, f = self.sim, self.folder
        if self.writer.frames == 0:
            self.writer.__exit__(None, None, None)
            atomic_write_bytes(f / SUMMARY, json.dumps(summary, indent=1).encode())
            return
        gps_t = np.asarray(self.gps_t, float) + 1.7e9
        gps_xy = np.asarray(self.gps_xy, float).reshape(-1, 2)
        self.writer.finish(
            name=f.name, provenance=Provenance("simulator", "navviz.drive", self.config.to_dict()),
            calibration=sim.calibration, georef=sim.georef,
            rates_hz={"camera": self.config.rate_hz / self.config.write_every, "laser": self.config.rate_hz,
                      "gps": self.config.gps_rate_hz, "pose": self.config.rate_hz},
            pose_stamp_s=np.asarray(self.stamps), poses_xyz_yaw=np.asarray(self.poses), gps_stamp_s=gps_t,
            gps_lat_lon=enu_to_lat_lon(gps_xy, sim.georef.origin_lat_lon), gps_enu_m=gps_xy, map_rgb=sim.map_rgb,
            route=sim.drawing.route,
        )
        d = f / DRIVE_DIR
        save_npy(d / "step_stamp_s.npy", np.asarray(self.stamps))
        save_npy(d / "step_frame.npy", np.asarray(self.frame_of_step, np.int64))
        save_npy(d / "estimate_xy_m.npy", np.asarray(self.estimate).reshape(-1, 2))
        save_npy(d / "route_s_m.npy", np.asarray(self.route_s))
        save_npy(d / "command.npy", np.asarray(self.commands).reshape(-1, 2))
        save_npy(d / "plan_vehicle_m.npy", np.asarray(self.plans, np.float32).reshape(-1, PLAN_POINTS, 2))
        save_npy(d / "plan_info.npy", np.asarray(self.plan_info).reshape(-1, 3))
        atomic_write_bytes(f / SUMMARY, json.dumps(summary, indent=1).encode())


def read_summary(folder: Path | str) -> dict | None:
    """The ``drive/summary.json`` of a session folder, or None when it is not a closed-loop run."""
    p = Path(folder) / SUMMARY
    return json.loads(p.read_text()) if p.is_file() else None


@dataclass(frozen=True)
class DriveStreams:
    """The decisions of a closed-loop session, by session frame: ``plan_vehicle_m (N, P, 2)``
    NaN-padded, ``estimate_xy_m (N, 2)``, ``command (N, 2)`` (m/s, 1/m), ``plan_info (N, 3)``;
    ``events`` each with the ``frame`` it happened at (the last frame written before it)."""

    plan_vehicle_m: np.ndarray
    estimate_xy_m: np.ndarray
    command: np.ndarray
    plan_info: np.ndarray
    events: tuple[dict, ...]
    summary: dict

    @classmethod
    def open(cls, folder: Path | str) -> DriveStreams | None:
        """The streams of a closed-loop session folder; None for any other session."""
        f = Path(folder)
        summary = read_summary(f)
        if summary is None or not (f / DRIVE_DIR / "step_frame.npy").is_file():
            return None
        frame_of_step = np.load(f / DRIVE_DIR / "step_frame.npy")
        written = np.flatnonzero(frame_of_step >= 0)
        last = np.maximum.accumulate(np.where(frame_of_step >= 0, frame_of_step, -1))

        def by_frame(name: str) -> np.ndarray:
            return np.load(f / DRIVE_DIR / name)[written]

        events = tuple(ev | {"frame": int(max(last[min(ev["step"], len(last) - 1)], 0))} for ev in summary["events"])
        return cls(by_frame("plan_vehicle_m.npy"), by_frame("estimate_xy_m.npy"), by_frame("command.npy"),
                   by_frame("plan_info.npy"), events, summary)

    def plan(self, frame: int) -> np.ndarray:
        """(n, 2) the planner's path at ``frame``, vehicle frame."""
        p = self.plan_vehicle_m[frame]
        return p[np.isfinite(p[:, 0])].astype(np.float64)
