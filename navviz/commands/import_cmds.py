"""``navviz import rosbag|kitti``: a logged drive from ROS bags, MCAP or KITTI raw becomes a session."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from navviz.errors import NavvizError


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, help="session folder to write, e.g. sessions/mydrive")
    p.add_argument("--overwrite", action="store_true", help="replace an existing session at --out")
    p.add_argument("--every", type=int, default=1, metavar="K", help="keep every K-th camera frame (default 1)")
    p.add_argument("--gps-noise", type=float, default=None, metavar="SIGMA_M",
                   help="make the low-cost GPS from the precise poses with this per-axis error, metres "
                   "(default: the simulator's model, a drifting bias plus white noise, 2.55 m); ROS bags use their "
                   "gps topic when they have one")
    p.add_argument("--seed", type=int, default=0, help="seed of the made low-cost GPS (recorded in the manifest)")
    p.add_argument("--route", type=Path, default=None, metavar="FILE",
                   help="the drawn route, FILE.gpx or FILE.geojson (default: a placeholder along the driven "
                   "trajectory; set one later with navviz route)")
    add_map_args(p)


def add_map_args(p: argparse.ArgumentParser) -> None:
    """``--map FILE.png --map-world FILE.pgw --map-crs CRS`` (shared with ``navviz map``)."""
    p.add_argument("--map", type=Path, default=None, metavar="FILE.png", help="plan-view map image to place")
    p.add_argument("--map-world", type=Path, default=None, metavar="FILE.pgw",
                   help="its world file (six lines: A D B E C F, pixel centres, in --map-crs units)")
    p.add_argument("--map-crs", default=None, metavar="CRS",
                   help="the world file's CRS, anything pyproj reads (EPSG:25832, EPSG:4326, a PROJ string)")


def map_spec_of(args: argparse.Namespace):  # noqa: ANN201 (MapSpec, imported lazily)
    """The ``MapSpec`` of the map flags, None when absent; all three or none."""
    from navviz.io.output import MapSpec

    given = [a for a in ("map", "map_world", "map_crs") if getattr(args, a) is not None]
    if not given:
        return None
    if len(given) != 3:
        raise NavvizError("--map, --map-world and --map-crs go together (a map image, its world file, its CRS)")
    return MapSpec(args.map, args.map_world, args.map_crs)


def _topics(values: list[str]) -> dict[str, str]:
    out = {}
    for v in values:
        role, sep, topic = v.partition("=")
        if not sep or not role or not topic:
            raise NavvizError(f"--topic {v!r}: expected ROLE=TOPIC, e.g. camera=/cam/image_raw/compressed")
        out[role] = topic
    return out


def _origin(value: str | None) -> tuple[float, float] | None:
    if value is None:
        return None
    try:
        lat, lon = (float(v) for v in value.split(","))
    except ValueError:
        raise NavvizError(f"--origin {value!r}: expected LAT,LON in degrees, e.g. 49.0111,8.4167") from None
    return lat, lon


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("import", help="import a logged drive: ROS 1/2 bags, MCAP, KITTI raw",
                       description="Import a logged drive as a navviz session (see docs/import.md).")
    isub = p.add_subparsers(dest="source", metavar="SOURCE")
    isub.required = True
    r = isub.add_parser(
        "rosbag", help="a ROS 1 .bag, a ROS 2 bag folder (sqlite3 or MCAP) or a plain .mcap",
        description="Import a ROS 1 .bag, ROS 2 bag folder (sqlite3 / MCAP) or plain .mcap through the pure-Python "
        "rosbags library (no ROS install). Roles by message type, or --topic ROLE=NAME: camera (CompressedImage or "
        "Image), camera_info, laser (PointCloud2), pose (Odometry, else the /tf chain map|odom -> vehicle frame), "
        "gps (NavSatFix, the low-cost one), rtk (NavSatFix, high accuracy: places the drive when --origin is not "
        "given). Mounts come from /tf_static. One frame per camera message; the nearest scan and the interpolated "
        "pose are matched by time.")
    r.add_argument("bag", type=Path, help="the bag file or ROS 2 bag folder")
    r.add_argument("--topic", action="append", default=[], metavar="ROLE=NAME",
                   help="set a role's topic (camera, camera_info, laser, pose, gps, rtk); repeatable")
    r.add_argument("--vehicle-frame", default="base_link", help="the vehicle frame in tf (default base_link; "
                   "base_footprint when base_link is not on the ground)")
    r.add_argument("--origin", default=None, metavar="LAT,LON", help="WGS84 degrees of the pose frame's (0, 0)")
    r.add_argument("--start", type=float, default=None, metavar="S", help="skip camera frames before S seconds")
    r.add_argument("--end", type=float, default=None, metavar="S", help="stop at S seconds from the bag's start")
    r.add_argument("--max-scan-offset", type=float, default=0.1, metavar="S",
                   help="refuse a frame whose nearest scan is further off in time (default 0.1 s)")
    r.add_argument("--max-pose-gap", type=float, default=0.5, metavar="S",
                   help="refuse a frame inside a gap of the precise poses longer than this (default 0.5 s)")
    _add_common(r)
    r.set_defaults(func=run_rosbag)
    k = isub.add_parser(
        "kitti", help="a KITTI raw *_sync drive folder",
        description="Import a KITTI raw drive (DATE/DATE_drive_NNNN_sync with image_02, velodyne_points, oxts; "
        "the calib_*.txt files in DATE/): rectified camera 2 with P_rect_02, Velodyne points (ring derived "
        "from elevation), OXTS as the precise pose; the low-cost GPS is made from it with --gps-noise.")
    k.add_argument("drive", type=Path, help="the *_sync folder (its parent holds calib_cam_to_cam.txt ...)")
    k.add_argument("--velodyne-height", type=float, default=1.73, metavar="M",
                   help="the Velodyne's height above the ground, placing the vehicle frame (default 1.73, KITTI's car)")
    _add_common(k)
    k.set_defaults(func=run_kitti)


def _gps_noise(args: argparse.Namespace):  # noqa: ANN202
    from navviz.io.output import DEFAULT_GPS_SIGMA_M, GpsNoise

    sigma = DEFAULT_GPS_SIGMA_M if args.gps_noise is None else args.gps_noise
    if not sigma >= 0:
        raise NavvizError(f"--gps-noise must be >= 0 metres, got {sigma}")
    return GpsNoise(sigma_m=sigma, seed=args.seed)


def run_rosbag(args: argparse.Namespace) -> int:
    from navviz.io.rosbag import RosbagOptions, import_rosbag

    try:
        opts = RosbagOptions(topics=_topics(args.topic), vehicle_frame=args.vehicle_frame, origin_lat_lon=_origin(args.origin),
                             every=args.every, start_s=args.start, end_s=args.end, max_scan_offset_s=args.max_scan_offset,
                             max_pose_gap_s=args.max_pose_gap, gps_noise=_gps_noise(args), map_spec=map_spec_of(args),
                             route_file=args.route)
    except ValueError as exc:
        raise NavvizError(str(exc)) from None
    t0 = time.perf_counter()
    got = import_rosbag(args.bag, args.out, opts, overwrite=args.overwrite, progress=True)
    dt = time.perf_counter() - t0
    print(f"{args.out}: {got['frames']} frames imported from {args.bag} in {dt:.1f} s ({got['frames'] / dt:.0f} frames/s)")
    for role, topic in got["roles"].items():
        print(f"  {role:<12} {topic}")
    if got["dropped_no_pose"] or got["dropped_no_scan"]:
        print(f"  dropped {got['dropped_no_pose']} frames outside the poses, {got['dropped_no_scan']} outside the laser")
    _route_note(args)
    return 0


def _route_note(args: argparse.Namespace) -> None:
    if args.route is None:
        print(f"  route: a placeholder along the driven trajectory; give the drawn one with "
              f"navviz route {args.out} --from FILE.gpx")


def run_kitti(args: argparse.Namespace) -> int:
    from navviz.io.kitti import KittiOptions, import_kitti

    opts = KittiOptions(every=args.every, gps_noise=_gps_noise(args), velodyne_height_m=args.velodyne_height,
                        map_spec=map_spec_of(args), route_file=args.route)
    t0 = time.perf_counter()
    n = import_kitti(args.drive, args.out, opts, overwrite=args.overwrite, progress=True)
    print(f"{args.out}: {n} frames imported from {args.drive} in {time.perf_counter() - t0:.1f} s")
    _route_note(args)
    return 0
