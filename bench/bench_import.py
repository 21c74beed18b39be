"""Import throughput and memory: a ROS 1 bag of 640x480 JPEG + 30k-point clouds -> a session.

Writes a short and a long synthetic bag with rosbags' ROS 1 writer (camera and laser at 10 Hz,
odometry at 50 Hz, GPS at 5 Hz, /tf_static), then, for each, measures in the same run
  - the baseline: reading and deserialising every message with rosbags alone (what any
    importer must pay), and
  - ``navviz.io.rosbag.import_rosbag`` on the same bag, with its progress bar,
alternating the two ``--repeat`` times and keeping the best of each (the machine is shared).
It prints frames/s of both, their ratio, the ratio of their CPU seconds (less sensitive to
other load than wall time), the process RSS sampled every 0.2 s during the import (flat memory:
the long bag's peak is close to the short one's) and the load average beside the figures.

    .venv/bin/python bench/bench_import.py [--frames 5000] [--short 500] [--repeat 2] [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import tempfile
import threading
import time
from pathlib import Path

import cv2
import numpy as np
import psutil
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.msg import get_types_from_msg

from navviz.io.rosbag import RosbagOptions, import_rosbag

TARGET_FPS = 150.0
H, W, POINTS = 480, 640, 30_000


def _variants(rng: np.random.Generator, n: int = 16) -> tuple[list[bytes], list[np.ndarray]]:
    """``n`` distinct 640x480 JPEGs (a textured street-like scene) and 30k-point cloud buffers."""
    jpegs, clouds = [], []
    yy, xx = np.mgrid[0:H, 0:W]
    for k in range(n):
        img = np.stack([(xx * (k + 1) % 256), (yy * 2 + k * 9) % 256, ((xx + yy) // 3) % 256], 2).astype(np.uint8)
        img = cv2.GaussianBlur(img, (5, 5), 0)
        img = (img.astype(np.int16) + rng.normal(0, 6, img.shape)).clip(0, 255).astype(np.uint8)
        jpegs.append(cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 85])[1].tobytes())
        rec = np.zeros(POINTS, np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("intensity", "<f4"),
                                          ("ring", "<u2"), ("time", "<f4")]))
        az, el = rng.uniform(-np.pi, np.pi, POINTS), rng.uniform(-0.26, 0.26, POINTS)
        r = rng.uniform(2, 60, POINTS)
        rec["x"], rec["y"], rec["z"] = r * np.cos(el) * np.cos(az), r * np.cos(el) * np.sin(az), r * np.sin(el)
        rec["intensity"], rec["ring"] = rng.uniform(0, 100, POINTS), rng.integers(0, 16, POINTS)
        clouds.append(np.frombuffer(rec.tobytes(), np.uint8))
    return jpegs, clouds


def write_bench_bag(path: Path, frames: int, seed: int = 0) -> Path:
    """The synthetic ROS 1 bag (see the module docstring)."""
    ts = get_typestore(Stores.ROS1_NOETIC)
    ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    g = ts.types
    rng = np.random.default_rng(seed)
    jpegs, clouds = _variants(rng)

    def hdr(t: float, frame: str):  # noqa: ANN202
        return g["std_msgs/msg/Header"](seq=0, stamp=g["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int(round(
            (t - int(t)) * 1e9))), frame_id=frame)

    V3, Q = g["geometry_msgs/msg/Vector3"], g["geometry_msgs/msg/Quaternion"]

    def tfs(t: float, parent: str, child: str, xyz, q):  # noqa: ANN001, ANN202
        return g["geometry_msgs/msg/TransformStamped"](header=hdr(t, parent), child_frame_id=child,
                                                       transform=g["geometry_msgs/msg/Transform"](
                                                           translation=V3(x=xyz[0], y=xyz[1], z=xyz[2]),
                                                           rotation=Q(x=q[0], y=q[1], z=q[2], w=q[3])))

    F = g["sensor_msgs/msg/PointField"]
    fields = [F(name=n, offset=o, datatype=d, count=1) for n, o, d in
              (("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("intensity", 12, 7), ("ring", 16, 4), ("time", 18, 7))]
    t0 = 1.7e9
    with Writer(path) as w:
        c = {name: w.add_connection(name, typ, typestore=ts) for name, typ in (
            ("/tf_static", "tf2_msgs/msg/TFMessage"), ("/camera/camera_info", "sensor_msgs/msg/CameraInfo"),
            ("/camera/image/compressed", "sensor_msgs/msg/CompressedImage"), ("/velodyne_points",
                                                                              "sensor_msgs/msg/PointCloud2"),
            ("/odom", "nav_msgs/msg/Odometry"), ("/gps/fix", "sensor_msgs/msg/NavSatFix"))}

        def put(topic: str, t: float, msg, typ: str) -> None:  # noqa: ANN001
            w.write(c[topic], int(t * 1e9), ts.serialize_ros1(msg, typ))

        put("/tf_static", t0, g["tf2_msgs/msg/TFMessage"](transforms=[
            tfs(t0, "base_link", "camera_optical_frame", (1.2, 0, 1.45), (-0.5, 0.5, -0.5, 0.5)),
            tfs(t0, "base_link", "velodyne", (0.3, 0, 1.9), (0, 0, 0, 1.0))]), "tf2_msgs/msg/TFMessage")
        f = 500.0
        roi = g["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
        put("/camera/camera_info", t0, g["sensor_msgs/msg/CameraInfo"](
            header=hdr(t0, "camera_optical_frame"), height=H, width=W, distortion_model="plumb_bob", D=np.zeros(5),
            K=np.array([f, 0, W / 2, 0, f, H / 2, 0, 0, 1.0]), R=np.eye(3).ravel(), P=np.zeros(12), binning_x=0,
            binning_y=0, roi=roi), "sensor_msgs/msg/CameraInfo")
        zero = V3(x=0.0, y=0.0, z=0.0)
        for k in range(frames * 5 + 5):  # odometry at 50 Hz, a straight drive east at 8 m/s
            t = t0 + 0.02 * k
            pose = g["geometry_msgs/msg/Pose"](position=g["geometry_msgs/msg/Point"](x=8 * 0.02 * k, y=0.0, z=0.0),
                                               orientation=Q(x=0.0, y=0.0, z=0.0, w=1.0))
            put("/odom", t, g["nav_msgs/msg/Odometry"](
                header=hdr(t, "map"), child_frame_id="base_link",
                pose=g["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
                twist=g["geometry_msgs/msg/TwistWithCovariance"](twist=g["geometry_msgs/msg/Twist"](
                    linear=zero, angular=zero), covariance=np.zeros(36))), "nav_msgs/msg/Odometry")
            if k % 10 == 0:
                put("/gps/fix", t, g["sensor_msgs/msg/NavSatFix"](
                    header=hdr(t, "gps"), status=g["sensor_msgs/msg/NavSatStatus"](status=0, service=1),
                    latitude=49.0 + 1e-7 * k, longitude=8.4 + 2e-6 * k, altitude=100.0, position_covariance=np.zeros(9),
                    position_covariance_type=0), "sensor_msgs/msg/NavSatFix")
            if k % 5 == 0 and k // 5 < frames:
                i = k // 5
                put("/velodyne_points", t, g["sensor_msgs/msg/PointCloud2"](
                    header=hdr(t, "velodyne"), height=1, width=POINTS, fields=fields, is_bigendian=False, point_step=22,
                    row_step=22 * POINTS, data=clouds[i % len(clouds)], is_dense=True), "sensor_msgs/msg/PointCloud2")
                put("/camera/image/compressed", t + 0.004, g["sensor_msgs/msg/CompressedImage"](
                    header=hdr(t + 0.004, "camera_optical_frame"), format="jpeg",
                    data=np.frombuffer(jpegs[i % len(jpegs)], np.uint8)), "sensor_msgs/msg/CompressedImage")
    return path


def _cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def raw_read_s(path: Path) -> float:
    """Seconds to read and deserialise every message with rosbags alone (the baseline)."""
    t0 = time.perf_counter()
    with AnyReader([path]) as r:
        for conn, _, raw in r.messages():
            r.deserialize(raw, conn.msgtype)
    return time.perf_counter() - t0


class RssSampler(threading.Thread):
    """Samples the RSS (MB) of this process and its children (the import's laser worker) every
    ``period_s`` until stopped."""

    def __init__(self, period_s: float = 0.2) -> None:
        super().__init__(daemon=True)
        self.period_s, self.samples, self._halt = period_s, [], threading.Event()
        self.proc = psutil.Process()

    def run(self) -> None:
        while not self._halt.is_set():
            rss = self.proc.memory_info().rss
            for child in self.proc.children(recursive=True):
                try:
                    rss += child.memory_info().rss
                except psutil.Error:  # it ended between the listing and the sample
                    pass
            self.samples.append(rss / 2**20)
            self._halt.wait(self.period_s)

    def stop(self) -> list[float]:
        self._halt.set()
        self.join()
        return self.samples


def measure(bag: Path, frames: int, out: Path, repeat: int) -> dict:
    """Best-of-``repeat`` wall and CPU seconds of the baseline and the import, alternated, and the
    import's RSS samples (of its best run)."""
    raw_read_s(bag)  # warms the page cache for both
    best: dict = {"base_s": np.inf, "imp_s": np.inf, "base_cpu": np.inf, "imp_cpu": np.inf}
    load0 = os.getloadavg()
    for _ in range(repeat):
        c0 = _cpu_s()
        base_s = raw_read_s(bag)
        best["base_s"], best["base_cpu"] = min(best["base_s"], base_s), min(best["base_cpu"], _cpu_s() - c0)
        sampler = RssSampler()
        sampler.start()
        t0, c0 = time.perf_counter(), _cpu_s()
        got = import_rosbag(bag, out, RosbagOptions(origin_lat_lon=(49.0, 8.4)), overwrite=True, progress=True)
        imp_s, imp_cpu = time.perf_counter() - t0, _cpu_s() - c0
        rss = np.array(sampler.stop())
        if imp_s < best["imp_s"]:
            best.update(imp_s=imp_s, rss=rss, n=got["frames"])
        best["imp_cpu"] = min(best["imp_cpu"], imp_cpu)
    best.update(frames=frames, load=(load0, os.getloadavg()))
    return best


def report(m: dict) -> None:
    fps, base_fps = m["n"] / m["imp_s"], m["frames"] / m["base_s"]
    rss, fifth = m["rss"], max(1, len(m["rss"]) // 5)
    (a1, a5, _), (b1, b5, _) = m["load"]
    print(f"--- {m['frames']} frames (load average 1/5 min: {a1:.1f}/{a5:.1f} before, {b1:.1f}/{b5:.1f} after)")
    print(f"baseline (rosbags read + deserialise, same bag): {base_fps:7.1f} frames/s ({m['base_s']:.1f} s, "
          f"{m['base_cpu']:.1f} CPU s)")
    print(f"navviz import rosbag                           : {fps:7.1f} frames/s ({m['imp_s']:.1f} s, "
          f"{m['imp_cpu']:.1f} CPU s, {m['n']} frames)")
    print(f"ratio import / raw read: {fps / base_fps:.2f} (CPU seconds: {m['base_cpu'] / m['imp_cpu']:.2f}); "
          f"target >= {TARGET_FPS:.0f} frames/s: {'met' if fps >= TARGET_FPS else 'NOT met'}")
    print(f"RSS MB during the import (with its worker): first fifth median {np.median(rss[:fifth]):.0f}, last fifth median "
          f"{np.median(rss[-fifth:]):.0f}, peak {rss.max():.0f} ({len(rss)} samples)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=5000, help="frames of the long bag")
    ap.add_argument("--short", type=int, default=500, help="frames of the short bag (0: none)")
    ap.add_argument("--repeat", type=int, default=2, help="baseline / import runs per bag (best kept)")
    ap.add_argument("--keep", type=Path, default=None, help="keep the bags and sessions here")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench_import_")) if args.keep is None else args.keep
    work.mkdir(parents=True, exist_ok=True)
    try:
        got = []
        for n in [k for k in (args.short, args.frames) if k > 0]:
            t0 = time.perf_counter()
            bag = write_bench_bag(work / f"drive{n}.bag", n)
            print(f"bag: {n} frames, {bag.stat().st_size / 2**30:.2f} GiB, written in {time.perf_counter() - t0:.0f} s")
            got.append(measure(bag, n, work / f"session{n}", args.repeat))
            report(got[-1])
            if args.keep is None:
                bag.unlink()
                shutil.rmtree(work / f"session{n}", ignore_errors=True)
        if len(got) == 2:
            print(f"peak RSS: {got[0]['rss'].max():.0f} MB on {got[0]['frames']} frames, {got[1]['rss'].max():.0f} MB "
                  f"on {got[1]['frames']} frames (flat memory: {got[1]['rss'].max() - got[0]['rss'].max():+.0f} MB)")
    finally:
        if args.keep is None:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
