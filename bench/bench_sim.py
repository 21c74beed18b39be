"""Benchmark: simulator frames per second (camera + laser) and session open time of a long drive.

1. Renders frames of the demo drive at full size (314x648 camera, 16 x 1800 laser) and
   prints frames/s, beside a baseline in the same run: the same kernels without culling
   (every box tested for every pixel / laser column), and the ratio.
2. Optionally (--demo) times a whole ``simulate`` of the demo route (wall and CPU seconds).
3. Writes a 36,000-frame session cheaply (8x8 images, 32 laser points a frame, through the
   real ``SessionWriter``), then times ``Session.open`` and the reader's RSS growth after
   opening it and reading 1,000 random frames.

    .venv/bin/python bench/bench_sim.py [--frames 40] [--demo] [--long-frames 36000]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import psutil

from navviz.geometry import T_world_vehicle
from navviz.session import DrawnRoute, Georef, HeadingLabel, LaserScan, Provenance, Session, SessionWriter
from navviz.sim import SimConfig, drive, simulate
from navviz.sim import render as R
from navviz.sim.appearance import make_appearance
from navviz.sim.boxes import Boxes
from navviz.sim.sensors import calibration, make_camera, make_laser
from navviz.sim.world import build_world


def _naive_frame(world, look, boxes, camera, laser, T) -> None:
    """The same kernels with culling switched off: every box on every pixel and column."""
    Tc = T @ camera.T_vehicle_camera
    h, w = camera.image_hw
    near, _ = R._near(boxes, Tc[:2, 3], R.CAMERA_RANGE_M)
    none = np.zeros(len(near))  # no distance bound: every box is tested
    full = np.tile(np.array([[0, w - 1, 0, h - 1]], np.int32), (len(near), 1))
    arrs = R._box_arrays(near)
    out = (np.zeros((h, w, 3), np.uint8), np.zeros((h, w), np.uint8), np.zeros((h, w), np.int32), np.zeros((h, w), np.float32))
    R._camera_kernel(camera.rays_camera, Tc[:3, :3], Tc[:3, 3].copy(), world.ground_class, world.x0_y0[0], world.x0_y0[1],
                     world.res_m, look.ground_rgb, look.noise_fine, look.noise_coarse, look.shadow, look.light, look.noise_amp,
                     look.sky_top, look.sky_horizon, look.haze, look.sun, *arrs, near.rgb.astype(np.float32), full, none, *out)
    Tl = T @ laser.T_vehicle_laser
    near, _ = R._near(boxes, Tl[:2, 3], laser.max_range_m)
    A, Rn = laser.rays_laser.shape[:2]
    spans = np.tile(np.array([[0.0, -np.pi - 1, np.pi + 1]]), (len(near), 1))
    R._laser_kernel(laser.rays_laser, float(np.arctan2(Tl[1, 0], Tl[0, 0])), Tl[:3, 3].copy(), world.ground_class,
                    world.x0_y0[0], world.x0_y0[1], world.res_m, *R._box_arrays(near), spans, np.zeros(len(near)), laser.max_range_m,
                    np.zeros((A, Rn)), np.zeros((A, Rn), np.uint8), np.zeros((A, Rn), np.int32))


def bench_render(frames: int) -> None:
    world = build_world(0)
    d = drive(world, SimConfig(route="demo"))
    look = make_appearance(world, 0)
    camera = make_camera((314, 648), 330.0, 1.2, 1.45, np.radians(5.0))
    laser = make_laser(16, 1800, 0.3, 1.9, 100.0, 0.02)
    idx = np.linspace(0, len(d.s_m) - 1, frames).astype(int)
    rng = np.random.default_rng(0)

    def frame(i, naive=False):
        T = T_world_vehicle(*d.poses_xyz_yaw[i])
        boxes = Boxes.concat([world.static, d.moving[i]])
        if naive:
            return _naive_frame(world, look, boxes, camera, laser, T)
        return render_camera_and_laser(world, look, boxes, camera, laser, T, rng)

    frame(idx[0]), frame(idx[0], naive=True)  # compile / warm up
    points = []
    t0, c0 = time.perf_counter(), time.process_time()
    for i in idx:
        points.append(frame(i))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sub = idx[:: max(len(idx) // 8, 1)]
    t1 = time.perf_counter()
    for i in sub:
        frame(i, naive=True)
    naive = (time.perf_counter() - t1) / len(sub)
    print(f"render: {frames / wall:.1f} frames/s camera+laser (wall, {cpu / frames * 1000:.0f} ms CPU a frame, "
          f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}); mean laser points {np.mean(points):.0f}")
    print(f"render baseline (no culling): {1 / naive:.2f} frames/s; culled / baseline = {naive / (wall / frames):.1f}x")


def render_camera_and_laser(world, look, boxes, camera, laser, T, rng) -> int:
    R.render_camera(world, look, boxes, camera, T)
    return len(R.cast_laser(world, boxes, laser, T, rng).points_vehicle_m)


def bench_demo(tmp: Path) -> None:
    t0, c0 = time.perf_counter(), time.process_time()
    out = simulate(SimConfig(route="demo"), tmp / "demo")
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    n = Session.open(out).num_frames
    print(f"simulate demo: {n} frames in {wall:.1f} s wall ({n / wall:.1f} frames/s incl. writing), {cpu:.1f} s CPU")


def write_long_session(folder: Path, frames: int) -> Path:
    """A ``frames``-long straight drive through the real writer: 8x8 images, 32 laser points a frame."""
    rng = np.random.default_rng(0)
    img = rng.integers(0, 255, (8, 8, 3), dtype=np.uint8)
    scan = LaserScan(rng.normal(0, 5, (32, 3)).astype(np.float32), np.full(32, 9, np.uint8), np.arange(32, dtype=np.uint8) % 16)
    stamps = 1.7e9 + 0.1 * np.arange(frames)
    with SessionWriter(folder) as wr:
        for i in range(frames):
            wr.add_frame(float(stamps[i]), img, scan, truth_route_s_m=0.5 * i)
        poses = np.stack([0.5 * np.arange(frames), np.zeros(frames), np.zeros(frames), np.zeros(frames)], 1)
        gps_t = stamps[::5]
        cam = make_camera((8, 8), 4.0, 1.2, 1.45, 0.1)
        wr.finish(name="long", provenance=Provenance("simulator", "bench.bench_sim", {}),
                  calibration=calibration(cam, make_laser(2, 8, 0.3, 1.9, 100.0, 0.0)),
                  georef=Georef(np.array([[0.5, 0, -10.0], [0, -0.5, 10.0]]), (30.0, 120.0)),
                  rates_hz={"camera": 10.0, "laser": 10.0, "gps": 2.0, "pose": 10.0}, pose_stamp_s=stamps,
                  poses_xyz_yaw=poses, gps_stamp_s=gps_t, gps_lat_lon=np.tile([30.0, 120.0], (len(gps_t), 1)),
                  gps_enu_m=poses[::5, :2], map_rgb=np.full((40, 40, 3), 240, np.uint8),
                  route=DrawnRoute(np.array([[0.0, 20.0], [40.0, 20.0]]), (HeadingLabel(0, 1, 0.0),)))
    return folder


def _anon_rss() -> int:
    """Anonymous (heap) resident bytes; file-backed pages of the memory-mapped arrays are not counted."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("RssAnon:"):
            return int(line.split()[1]) * 1024
    return 0


def bench_open(tmp: Path, frames: int) -> None:
    t0 = time.perf_counter()
    folder = write_long_session(tmp / "long", frames)
    print(f"wrote a {frames}-frame session in {time.perf_counter() - t0:.1f} s")
    proc = psutil.Process()
    times = []
    for _ in range(5):
        t = time.perf_counter()
        s = Session.open(folder)
        times.append(time.perf_counter() - t)
    rss0, anon0 = proc.memory_info().rss, _anon_rss()
    s = Session.open(folder)
    rng = np.random.default_rng(0)
    for i in rng.integers(0, frames, 1000):
        s.image(int(i)), s.laser(int(i))
    s.pose_at_frames(np.arange(0, frames, 100))
    rss1, anon1 = proc.memory_info().rss, _anon_rss()
    print(f"Session.open of {frames} frames: median {statistics.median(times) * 1000:.1f} ms "
          f"(max {max(times) * 1000:.1f} ms); after 1,000 random frames RSS +{(rss1 - rss0) / 2**20:.1f} MiB "
          f"(anonymous +{(anon1 - anon0) / 2**20:.1f} MiB; the rest is page cache of the mapped files)")
    small = write_long_session(tmp / "short", 100)
    t = time.perf_counter()
    Session.open(small)
    print(f"Session.open of 100 frames: {(time.perf_counter() - t) * 1000:.1f} ms (the long/short ratio shows O(1) open)")
    assert isinstance(s.laser(0), LaserScan)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=40, help="frames to render for the frames/s figure")
    ap.add_argument("--demo", action="store_true", help="also time a whole demo simulate (about a minute)")
    ap.add_argument("--long-frames", type=int, default=36_000, help="frames of the long session for the open time")
    args = ap.parse_args()
    bench_render(args.frames)
    with tempfile.TemporaryDirectory() as tmp:
        if args.demo:
            bench_demo(Path(tmp))
        bench_open(Path(tmp), args.long_frames)


if __name__ == "__main__":
    main()
