"""Speed of the cost map (path to ground + fusion) and of the planner, same-run baselines.

    .venv/bin/python bench/bench_costmap.py [--repeats 50]

Scene: a 314x648 camera like the simulator's, a curved path image, a 29k-point scan with
obstacles, the default grid (0-30 m x +/-15 m, 0.2 m: 150 x 150 cells). Prints median
milliseconds of

- ``CostMapBuilder.build`` (warpPerspective path layer + near field + laser cast +
  kernels; the cell geometry is set up once per camera, also timed),
  beside a naive version measured in the same run (``cv2.projectPoints`` of every cell
  centre on each call, nearest-pixel lookup, ``scipy.ndimage`` filters), and
- ``plan_path`` (2197 three-arc candidates, lattice prebuilt once), beside scoring the
  same candidates one by one in a Python loop.

Targets (issue 5): cost map <= 5 ms, planner <= 20 ms on this machine.
"""

from __future__ import annotations

import argparse

import cv2
import numpy as np
from scipy import ndimage
from timing import median_ms, timing_ms  # noqa: E402 - bench/ is on sys.path when run as a script

from navviz.costmap import CostMap, CostMapBuilder, CostMapConfig, PlannerConfig, build_lattice, plan_path
from navviz.costmap.planner import Lattice
from navviz.geometry import R_VEHICLE_CAMERA_NOMINAL, invert_T, make_T
from navviz.labels import footprint_mask
from navviz.session import Calibration, LaserScan


def scene(seed: int = 0) -> tuple[Calibration, np.ndarray, LaserScan]:
    """Simulator-like camera, a left-curving path image and a 29k-point scan."""
    h, w, f, pitch = 314, 648, 420.0, 0.06
    K = np.array([[f, 0, w / 2], [0, f, h / 2], [0, 0, 1.0]])
    c, s = np.cos(pitch), np.sin(pitch)
    R = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]) @ R_VEHICLE_CAMERA_NOMINAL
    cal = Calibration(K, np.zeros(5), (h, w), make_T(R, np.array([1.5, 0, 1.6])),
                      make_T(np.eye(3), np.array([1.0, 0, 1.9])))
    a = np.linspace(0, np.pi / 3, 100)
    centre = np.vstack([np.stack([np.linspace(0, 8, 40), np.zeros(40)], 1),
                        np.stack([8 + 20 * np.sin(a), 20 * (1 - np.cos(a))], 1)])
    prob = footprint_mask(centre, 3.0, cal, 30.0).astype(np.float32)
    rng = np.random.default_rng(seed)
    n = 29_000
    az, r = rng.uniform(-np.pi, np.pi, n), rng.uniform(2, 40, n)
    pts = np.stack([r * np.cos(az), r * np.sin(az), rng.uniform(-0.05, 3.0, n)], 1).astype(np.float32)
    return cal, prob, LaserScan(pts, np.zeros(n, np.uint8), np.zeros(n, np.uint8))


def naive_cost_map(prob: np.ndarray, scan: LaserScan, cal: Calibration, cfg: CostMapConfig) -> np.ndarray:
    """The straightforward way: project every cell centre each call, look up, filter."""
    g = cfg.grid
    X, Y = g.shape
    x, y = g.centres()
    xx, yy = np.meshgrid(x, y, indexing="ij")
    pts = np.stack([xx.ravel(), yy.ravel(), np.zeros(X * Y)], 1)
    T = invert_T(cal.T_vehicle_camera)
    cam = pts @ T[:3, :3].T + T[:3, 3]
    front = cam[:, 2] > 0.1
    rvec, _ = cv2.Rodrigues(T[:3, :3])
    uv, _ = cv2.projectPoints(pts, rvec, T[:3, 3], cal.K, cal.dist)
    uv = np.floor(uv.reshape(-1, 2)).astype(int)
    h, w = cal.image_hw
    ok = front & (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
    P = np.zeros(X * Y, np.float32)
    P[ok] = prob[uv[ok, 1], uv[ok, 0]]
    p = scan.points_vehicle_m
    keep = (p[:, 2] >= cfg.obstacle_min_z_m) & (p[:, 2] <= cfg.obstacle_max_z_m)
    ixy, inside = g.cell_of(p[keep, :2])
    obst = np.zeros((X, Y), bool)
    obst[ixy[inside, 0], ixy[inside, 1]] = True
    Ps = ndimage.gaussian_filter(P.reshape(X, Y), cfg.path_sigma_m / g.cell_m)
    d = ndimage.distance_transform_edt(~obst) * g.cell_m
    return np.clip(Ps - np.exp(-d**2 / (2 * cfg.obstacle_sigma_m**2)), 0, 1)


def loop_plan(cm: CostMap, lat: Lattice, cfg: PlannerConfig) -> int:
    """Score each candidate on its own (Python loop): the obvious way."""
    best, best_score = -1, np.inf
    for i in range(len(lat.xy_m)):
        ixy, inside = cm.cell_of(lat.xy_m[i])
        cost = cm.cost[ixy[:, 0], ixy[:, 1]]
        if (cm.obstacle_distance_m[ixy[inside, 0], ixy[inside, 1]] < cfg.clearance_m).any():
            continue
        score = cost.sum() + cfg.curvature_weight * float((lat.curvature_1pm[i] ** 2).sum())
        if score < best_score:
            best, best_score = i, score
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=50)
    args = ap.parse_args()
    cv2.setNumThreads(1)
    cal, prob, scan = scene()
    cfg = CostMapConfig()
    t_setup = median_ms(lambda: CostMapBuilder(cal, cfg), max(3, args.repeats // 10))
    builder = CostMapBuilder(cal, cfg)
    t_cm, b_cm = timing_ms(lambda: builder.build(prob, scan), args.repeats)
    t_naive, b_naive = timing_ms(lambda: naive_cost_map(prob, scan, cal, cfg), args.repeats)
    print(f"cost map {cfg.grid.shape[0]}x{cfg.grid.shape[1]} cells: CostMapBuilder.build median {t_cm:.2f} ms, "
          f"best {b_cm:.2f} ms per frame (target <= 5 ms); naive median {t_naive:.2f} ms, best {b_naive:.2f} ms; "
          f"ratio {t_naive / t_cm:.1f}x faster; "
          f"builder setup (once per camera) {t_setup:.2f} ms")
    cm = builder.build(prob, scan)
    pcfg = PlannerConfig()
    t_lat = median_ms(lambda: build_lattice(pcfg, cm.grid), max(3, args.repeats // 10))
    lat = build_lattice(pcfg, cm.grid)
    t_plan, b_plan = timing_ms(lambda: plan_path(cm, None, pcfg, lat), args.repeats)
    t_loop = median_ms(lambda: loop_plan(cm, lat, pcfg), max(3, args.repeats // 10))
    print(f"planner {len(lat.xy_m)} candidates x {lat.xy_m.shape[1]} points: plan_path median {t_plan:.2f} ms, "
          f"best {b_plan:.2f} ms (target <= 20 ms); per-candidate loop {t_loop:.2f} ms, ratio {t_loop / t_plan:.1f}x faster; "
          f"lattice build (once per config) {t_lat:.1f} ms")


if __name__ == "__main__":
    main()
