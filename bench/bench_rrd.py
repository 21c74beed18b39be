"""Memory of a long Rerun export: RSS over a 2,000-frame drive, and file MB per frame.

Writes a cheap synthetic drive with the session writer (tiny images, a few thousand laser
points a scan), exports it with ``navviz.log.export`` (the file sink is set before the first
log call) and samples the process RSS every 100 frames. The baseline is the RSS measured in
the same run just before the first frame is logged; flat memory means the RSS at the end is
close to it and does not grow with the frames logged.

    .venv/bin/python bench/bench_rrd.py [--frames 2000] [--products] [--keep DIR]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import psutil

from navviz.geometry import R_VEHICLE_CAMERA_NOMINAL, make_T
from navviz.log.export import log_drive
from navviz.log.recording import close_recording, new_recording
from navviz.log.stages import ExportConfig
from navviz.session import Calibration, DrawnRoute, Georef, HeadingLabel, LaserScan, Provenance, Session, SessionWriter


def write_long_drive(folder: Path, frames: int, h: int = 96, w: int = 192, points: int = 4000, seed: int = 0) -> Path:
    """A gently curving drive at 5 m/s, 10 Hz, smooth images and ``points`` laser points a scan."""
    rng = np.random.default_rng(seed)
    t = 0.1 * np.arange(frames)
    yaw = 0.2 * np.sin(t / 20.0)
    xy = np.cumsum(np.stack([0.5 * np.cos(yaw), 0.5 * np.sin(yaw)], 1), 0)
    base = (np.linspace(0, 255, w)[None, :, None] * np.ones((h, 1, 3))).astype(np.uint8)
    with SessionWriter(folder) as wr:
        for i in range(frames):
            img = np.roll(base, i, axis=1)
            pts = rng.normal(0, 8, (points, 3)).astype(np.float32)
            scan = LaserScan(pts, rng.integers(0, 255, points, dtype=np.uint8),
                             rng.integers(0, 16, points, dtype=np.uint8))
            wr.add_frame(float(t[i]), img, scan)
        poses = np.concatenate([xy, np.zeros((frames, 1)), yaw[:, None]], 1)
        lat_lon = np.stack([30.0 + xy[::5, 1] / 111_000.0, 120.0 + xy[::5, 0] / 96_000.0], 1)
        f = 0.8 * w
        calib = Calibration(np.array([[f, 0, w / 2], [0, f, h / 2], [0, 0, 1.0]]), np.zeros(5), (h, w),
                            make_T(R_VEHICLE_CAMERA_NOMINAL, np.array([1.0, 0.0, 1.5])), np.eye(4))
        lo, hi = xy.min(0) - 50, xy.max(0) + 50
        res = 1.0
        A = np.array([[res, 0, lo[0]], [0, -res, hi[1]]])
        map_rgb = np.full((int(hi[1] - lo[1]), int(hi[0] - lo[0]), 3), 230, np.uint8)
        route_px = Georef(A, (30.0, 120.0)).world_to_px(xy[::50])
        wr.finish(name=folder.name, provenance=Provenance("simulator", "bench.bench_rrd", {"seed": seed}),
                  calibration=calib, georef=Georef(A, (30.0, 120.0)),
                  rates_hz={"camera": 10.0, "laser": 10.0, "gps": 2.0, "pose": 10.0},
                  pose_stamp_s=t, poses_xyz_yaw=poses, gps_stamp_s=t[::5], gps_lat_lon=lat_lon,
                  gps_enu_m=xy[::5], map_rgb=map_rgb, route=DrawnRoute(route_px, (HeadingLabel(0, 1, 0.0),)))
    return folder


def rss_mb() -> tuple[float, float]:
    """(RSS, anonymous RSS) of this process in MB. The reader memory-maps the laser arrays, and
    the mapped file pages it touched count in RSS but not in RssAnon (the heap, rerun's
    buffers included), so RssAnon is the number that shows whether logging holds data."""
    rss = psutil.Process().memory_info().rss / 2**20
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("RssAnon:"):
                return rss, int(line.split()[1]) / 1024
    except OSError:
        pass
    return rss, float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=2000)
    ap.add_argument("--products", action="store_true", help="also run the stages (geometric path, cost map)")
    ap.add_argument("--keep", type=Path, default=None, help="keep the drive and the .rrd in this folder")
    args = ap.parse_args()
    work = args.keep or Path(tempfile.mkdtemp(prefix="bench_rrd_"))
    work.mkdir(parents=True, exist_ok=True)
    drive = work / "long_drive"
    if drive.exists():
        shutil.rmtree(drive)
    t0 = time.perf_counter()
    session = Session.open(write_long_drive(drive, args.frames))
    print(f"wrote a {args.frames}-frame drive in {time.perf_counter() - t0:.1f} s")

    out = work / "long_drive.rrd"
    cfg = ExportConfig(products=args.products, variant="geometric" if args.products else None)
    rec = new_recording("bench", rrd_path=out)
    samples: list[tuple[int, float, float]] = []
    baseline: list[tuple[float, float]] = []

    def progress(done: int, total: int) -> None:
        if done == 1:
            baseline.append(rss_mb())
        if done % 100 == 0 or done == total:
            samples.append((done, *rss_mb()))

    t1 = time.perf_counter()
    log_drive(rec, session, cfg, progress=progress)
    close_recording(rec)
    dt = time.perf_counter() - t1
    end = rss_mb()
    size_mb = out.stat().st_size / 2**20
    print("frames  rss_MB  anon_MB")
    for n, r, a in samples:
        print(f"{n:6d}  {r:7.1f}  {a:7.1f}")
    q = next(s for s in samples if s[0] >= args.frames // 4)
    for k, name in ((1, "RSS"), (2, "anon RSS")):
        b = baseline[0][k - 1]
        slope = (samples[-1][k] - q[k]) / max(1, samples[-1][0] - q[0]) * 1000
        print(f"{name}: baseline (first frame logged) {b:.1f} MB, last sample {samples[-1][k]:.1f} MB, "
              f"after close {end[k - 1]:.1f} MB; ratio last/baseline {samples[-1][k] / b:.3f}; "
              f"growth over the last 3/4 {slope:.1f} MB per 1000 frames = {slope / 1000:.4f} MB per frame")
    off = np.asarray(session.laser_offsets)
    mapped = (off[-1] - off[q[0]]) * (12 + 1 + 1) / 2**20 / max(1, samples[-1][0] - q[0]) * 1000
    print(f"for reference: the laser arrays the reader memory-maps ({mapped:.1f} MB per 1000 frames here) "
          f"count in RSS as file-backed pages, not in anon RSS")
    print(f".rrd {size_mb:.1f} MB = {size_mb / args.frames:.3f} MB per frame; export {dt:.1f} s = "
          f"{args.frames / dt:.0f} frames/s")
    if args.keep is None:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
