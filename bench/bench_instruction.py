"""Benchmark: bulk instruction rendering (frames per second), against a naive baseline.

The renderer warps only the output crop out of the map (one cv2.warpAffine, output-sized)
and draws the short route polyline. The baseline, measured in the same run, rotates the
whole map about the vehicle and then crops (what a first implementation often does).

    .venv/bin/python bench/bench_instruction.py [--frames 3000] [--session sessions/test]
"""

from __future__ import annotations

import argparse
import time

import cv2
import numpy as np

from navviz.route import InstructionConfig, InstructionRenderer, route_points
from navviz.session import DrawnRoute, Georef, HeadingLabel


def synthetic_map(size_px: int = 2400, res_m: float = 0.25) -> tuple[np.ndarray, Georef, DrawnRoute]:
    """A web-style map with a road grid every 120 m and a route along some of it."""
    m = np.full((size_px, size_px, 3), (238, 234, 226), np.uint8)
    step, half = int(120 / res_m), int(4 / res_m)
    for c in range(step // 2, size_px, step):
        m[:, c - half:c + half] = 255
        m[c - half:c + half, :] = 255
    a, b = step // 2, step // 2 + 3 * step
    pts = np.array([[a, b], [a, a], [b, a], [b, b]], np.float64)
    route = DrawnRoute(pts, (HeadingLabel(0, 1, np.pi / 2), HeadingLabel(1, 2, 0.0), HeadingLabel(2, 3, -np.pi / 2)))
    georef = Georef(np.array([[res_m, 0, 0.0], [0, -res_m, size_px * res_m]]), (30.0, 120.0))
    return m, georef, route


def naive(map_rgb: np.ndarray, georef: Georef, center_xy_m: np.ndarray, heading_rad: float,
          cfg: InstructionConfig) -> np.ndarray:
    """Rotate the whole map about the vehicle so the heading points up, then crop."""
    u, v = georef.world_to_px(center_xy_m[None])[0]
    R = cv2.getRotationMatrix2D((float(u), float(v)), 90.0 - float(np.degrees(heading_rad)), 1.0)
    rot = cv2.warpAffine(map_rgb, R, (map_rgb.shape[1], map_rgb.shape[0]))
    half = int(cfg.extent_m / georef.metres_per_px / 2)
    crop = rot[int(v) - half:int(v) + half, int(u) - half:int(u) + half]
    return cv2.resize(crop, (cfg.size_px, cfg.size_px))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=3000)
    ap.add_argument("--session", default=None, help="also render every frame of this session")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    cfg = InstructionConfig()
    map_rgb, georef, drawn = synthetic_map()
    rp = route_points(drawn, georef, 2.0)
    renderer = InstructionRenderer(map_rgb, georef, rp, cfg)
    s = np.linspace(0, rp.length_m - 1, args.frames)
    xy = np.stack([np.interp(s, rp.s_m, rp.xy_m[:, 0]), np.interp(s, rp.s_m, rp.xy_m[:, 1])], 1)
    heading = np.interp(s, rp.s_m, np.unwrap(rp.heading_rad))
    renderer.render(xy[0], heading[0], s[0], fake="left")  # warm caches
    rates = {}
    print("rates per second of wall time and of this process's CPU time (the machine is shared: the CPU "
          "rate is what one free core gives)")
    for fake in (None, "straight", "left"):
        t, c = time.perf_counter(), time.process_time()
        for k in range(args.frames):
            renderer.render(xy[k], heading[k], s[k], fake=fake)
        rates[fake] = args.frames / (time.process_time() - c)
        print(f"renderer, {fake or 'real'} instructions: {args.frames / (time.perf_counter() - t):.0f} frames/s wall, "
              f"{rates[fake]:.0f} frames/s CPU ({cfg.size_px} px, {cfg.extent_m:g} m, "
              f"map {map_rgb.shape[1]}x{map_rgb.shape[0]} px, 1 thread)")
    n_base = max(20, args.frames // 50)
    c = time.process_time()
    for k in range(n_base):
        naive(map_rgb, georef, xy[k], heading[k], cfg)
    base = n_base / (time.process_time() - c)
    print(f"baseline (rotate the whole map, crop): {base:.0f} frames/s CPU; ratio renderer / baseline: "
          f"{rates[None] / base:.0f}x")
    if args.session:
        from navviz.route import frame_instruction, load_alignment
        from navviz.session import Session

        session = Session.open(args.session)
        al, _ = load_alignment(session.folder)
        r = InstructionRenderer.for_session(session, al.settings, cfg)
        t, c = time.perf_counter(), time.process_time()
        for f in range(session.num_frames):
            frame_instruction(session, al, f, source="gps", renderer=r)
        wall, cpu = time.perf_counter() - t, time.process_time() - c
        print(f"{session.name}: all {session.num_frames} frames via frame_instruction (GPS source): "
              f"{session.num_frames / wall:.0f} frames/s wall, {session.num_frames / cpu:.0f} frames/s CPU")


if __name__ == "__main__":
    main()
