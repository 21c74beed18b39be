"""A simple controller: pure pursuit on the planner's path, a speed that respects the path's
curvature and where it stops, and kinematic (unicycle on the rear axle) motion.

Pure pursuit (Coulter 1992): steer onto the circle through the rear axle and the path point
one look-ahead distance away, curvature ``2 y / L^2`` in the vehicle frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navviz.costmap import PlannedPath
from navviz.geometry import wrap_angle

FRONT_M = 3.65  # the vehicle's front ahead of the rear axle (simulator car: 1.4 + 4.5 / 2)


@dataclass(frozen=True)
class ControlConfig:
    """Limits of the controller and the vehicle."""

    cruise_mps: float = 8.0  # top speed
    lookahead_min_m: float = 4.0  # pure-pursuit look-ahead, min
    lookahead_s: float = 0.6  # ... plus this many seconds of travel
    max_curvature_1pm: float = 0.2  # the tightest turn (5 m radius)
    lateral_accel_mps2: float = 1.8  # speed limit in curves, as the simulator's driver
    accel_mps2: float = 1.5  # speeding up
    brake_mps2: float = 3.0  # comfortable braking, to stop before an obstacle
    max_brake_mps2: float = 8.0  # the hardest braking
    stop_gap_m: float = 2.0  # gap kept between the front and where the plan stops


@dataclass(frozen=True)
class Command:
    """What the controller asks for: ``v_mps`` target speed, ``curvature_1pm`` (left +)."""

    v_mps: float
    curvature_1pm: float


def pursuit_curvature(path_vehicle_xy_m: np.ndarray, lookahead_m: float) -> float:
    """Curvature (1/m, left +) towards the path point ``lookahead_m`` from the rear axle."""
    xy = np.asarray(path_vehicle_xy_m, float).reshape(-1, 2)
    if len(xy) < 2:
        return 0.0
    d = np.linalg.norm(xy, axis=1)
    k = np.flatnonzero(d >= lookahead_m)
    x, y = xy[k[0]] if len(k) else xy[-1]
    dist2 = x * x + y * y
    return 0.0 if dist2 < 1e-6 else float(2.0 * y / dist2)


def target_speed(plan: PlannedPath, v_mps: float, cfg: ControlConfig) -> float:
    """The speed the path allows: the curvature limit over the next few seconds of it, and
    stopping before the point where the planner says it stops."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(plan.xy_vehicle_m, axis=0), axis=1))])
    ahead = s <= max(2.5 * v_mps, 6.0)
    k = float(np.abs(plan.curvature_1pm[ahead]).max()) if ahead.any() else 0.0
    v = min(cfg.cruise_mps, float(np.sqrt(cfg.lateral_accel_mps2 / max(k, 1e-6))))
    if plan.stop_m is not None:
        free = plan.stop_m - FRONT_M - cfg.stop_gap_m
        v = min(v, float(np.sqrt(2.0 * cfg.brake_mps2 * max(free, 0.0))))
    if not plan.clear:
        v = 0.0
    return v


def command(plan: PlannedPath, v_mps: float, cfg: ControlConfig) -> Command:
    """Pure pursuit and the path's speed for the vehicle at speed ``v_mps``."""
    lookahead = cfg.lookahead_min_m + cfg.lookahead_s * v_mps
    k = float(np.clip(pursuit_curvature(plan.xy_vehicle_m, lookahead), -cfg.max_curvature_1pm, cfg.max_curvature_1pm))
    return Command(target_speed(plan, v_mps, cfg), k)


def move(xy_m: np.ndarray, yaw_rad: float, v_mps: float, cmd: Command, dt_s: float,
         cfg: ControlConfig) -> tuple[np.ndarray, float, float]:
    """One step of the kinematic vehicle: speed towards the command within the acceleration
    limits, then an arc of the commanded curvature. Returns (xy (2,), yaw, speed)."""
    if cmd.v_mps >= v_mps:
        v = min(cmd.v_mps, v_mps + cfg.accel_mps2 * dt_s)
    else:
        v = max(cmd.v_mps, v_mps - cfg.max_brake_mps2 * dt_s, 0.0)
    ds = 0.5 * (v + v_mps) * dt_s
    dyaw = ds * cmd.curvature_1pm
    mid = yaw_rad + 0.5 * dyaw
    xy = np.asarray(xy_m, float) + ds * np.array([np.cos(mid), np.sin(mid)])
    return xy, float(wrap_angle(yaw_rad + dyaw)), float(v)
