"""``navviz costmap`` and ``navviz label``: look at one frame's cost map or weak label."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, cast

import cv2
import numpy as np

from navviz.costmap import (
    CostMap,
    cost_map_mesh,
    path_deviation,
    render_cost_map,
    save_ros_map,
)
from navviz.directions import DIRECTIONS, Direction
from navviz.errors import NavvizError, SessionError
from navviz.labels import LabelConfig, check_labels, weak_label
from navviz.session import Session, atomic_write_bytes
from navviz.session import layout as L
from navviz.session.classes import drivable_mask

if TYPE_CHECKING:
    from navviz.frame import FrameProducts

OUT_KINDS = (".png", ".npy", ".pgm", ".yaml", ".ply", ".glb", ".obj")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("costmap", help="build one frame's navigation cost map and write it out",
                       description="Predict the path of a frame (the shipped model, or --real-path for the weak "
                       "label), fuse it with the laser obstacles into the cost map, plan on it, and write it: "
                       ".png top view (forward up; green dots: the human trajectory, white: the planned path), "
                       ".npy layers (5, X, Y) = potential, cost, path layer, obstacle, known; .pgm/.yaml ROS "
                       "map_server files; .ply/.glb/.obj mesh coloured by cost.")
    p.add_argument("session", help="session folder")
    p.add_argument("--frame", type=int, help="frame index")
    p.add_argument("--drive", action="store_true",
                   help="instead of one frame: NLL of the human trajectory and planner deviation/clearance over "
                   "every --every-th frame (planner direction: the simulator's junction truth where known)")
    p.add_argument("--every", type=int, default=10, help="with --drive: every K-th frame")
    p.add_argument("--json", action="store_true", help="with --drive: print the summary as JSON")
    p.add_argument("--variant", default=None, help="shipped model variant (default: the UI's default)")
    p.add_argument("--weights", default=None, help="a generator .safetensors instead of the shipped one")
    p.add_argument("--source", choices=("gps", "pose"), default="gps",
                   help="instruction centred on the low-cost GPS fix (default) or the precise pose")
    p.add_argument("--offset", default=None, metavar="LAT,LON[,YAW_DEG]",
                   help="extra localization error: metres left, metres ahead, degrees CCW")
    p.add_argument("--fake", choices=DIRECTIONS, default=None, help="inject a fake instruction")
    p.add_argument("--real-path", action="store_true", help="use the weak label as the path (no model)")
    p.add_argument("--plan", choices=("auto", "none", *DIRECTIONS), default="auto",
                   help="planner direction (auto: the --fake direction if given, else the simulator's junction "
                   "truth near a junction, else any; none: do not plan)")
    p.add_argument("--scale", type=int, default=3, help="PNG pixels per cell")
    p.add_argument("--out", help=f"output file ({', '.join(OUT_KINDS)}), with --frame")
    p.set_defaults(func=run_costmap)

    p = sub.add_parser("label", help="draw one frame's weak path label, or check a drive's labels against truth",
                       description="Weak label of a frame (--frame K --out x.png): path green, obstacle red, unknown "
                       "as is; prints the pixel counts and, with simulator truth, the share of path pixels that are "
                       "drivable. With --check: that share over every --every-th frame of the drive.")
    p.add_argument("session", help="session folder")
    p.add_argument("--frame", type=int, help="frame index")
    p.add_argument("--check", action="store_true", help="check the labels of the whole drive against truth")
    p.add_argument("--every", type=int, default=10, help="with --check: every K-th frame")
    p.add_argument("--width", type=float, default=LabelConfig().vehicle_width_m, help="vehicle width, metres")
    p.add_argument("--max-distance", type=float, default=LabelConfig().max_distance_m, help="metres of trajectory")
    p.add_argument("--out", help="output .png (with --frame)")
    p.set_defaults(func=run_label)


def parse_offset(text: str | None):  # noqa: ANN201  (navviz.route.instruction.Offset, imported lazily)
    """``"lat,lon[,yaw_deg]"`` -> ``Offset`` (None for None)."""
    if text is None:
        return None
    from navviz.route.instruction import Offset

    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise NavvizError(f"--offset: expected LAT,LON[,YAW_DEG] numbers, got {text!r}") from None
    if len(vals) not in (2, 3) or not np.all(np.isfinite(vals)) or max(abs(vals[0]), abs(vals[1])) > 1000:
        raise NavvizError(f"--offset: expected 2 or 3 finite numbers (metres within +-1000), got {text!r}")
    return Offset(vals[0], vals[1], float(np.radians(vals[2])) if len(vals) == 3 else 0.0)


def _check_frame(session: Session, frame: int) -> None:
    if not 0 <= frame < session.num_frames:
        raise NavvizError(f"{session.folder}: --frame {frame} outside 0..{session.num_frames - 1}")


def predictor_name(args: argparse.Namespace) -> str:
    """The predictor the flags name: the weak label (``--real-path``), a checkpoint
    (``--weights``) or a shipped model (``--variant``, default the web tool's)."""
    from navviz.frame import WEAK_LABEL
    from navviz.model import DEFAULT_VARIANT

    if args.real_path:
        return WEAK_LABEL
    return str(args.weights) if args.weights else (args.variant or DEFAULT_VARIANT)


def frame_runner(session: Session, args: argparse.Namespace) -> Callable[[int], FrameProducts]:
    """``frame -> FrameProducts`` of ``navviz.frame.run_frame`` for the flags' predictor,
    instruction (``--source``, ``--offset``, ``--fake``) and planner direction (``--plan``)."""
    from navviz.frame import FrameStages, Probe, run_frame
    from navviz.route.instruction import Offset

    stages = FrameStages.open(session)
    name = predictor_name(args)
    offset = parse_offset(args.offset) or Offset()
    direction = planner_direction(session, args)

    def run(i: int) -> FrameProducts:
        probe = Probe(name, fake=args.fake, offset=offset, centre=args.source, plan=direction(i))
        return run_frame(stages, i, probe, stages.label(i), plan=args.plan != "none")

    return run


def junction_directions(session: Session, before: int = 20, after: int = 15) -> Callable[[int], Direction | None]:
    """``frame -> direction``: the turn taken at a simulator junction within ``before`` frames
    ahead / ``after`` frames past it (``truth/junctions.json``), else None (any)."""
    path = session.folder / L.TRUTH_JUNCTIONS
    if not path.is_file():
        return lambda i: None
    try:
        junctions = json.loads(path.read_text())
        spans = [(int(j["frame"]) - before, int(j["frame"]) + after, str(j["taken"])) for j in junctions]
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise SessionError(path, f"malformed junctions ({exc})") from None
    odd = sorted({d for _, _, d in spans} - set(DIRECTIONS))
    if odd:
        raise SessionError(path, f"malformed junctions (taken {odd[0]!r}: not one of {', '.join(DIRECTIONS)})")
    return lambda i: next((cast(Direction, d) for a, b, d in spans if a <= i <= b), None)


def cost_map_layers(cm: CostMap) -> np.ndarray:
    """(5, X, Y) float32: potential, cost, path layer, obstacle (0/1), known (0/1)."""
    return np.stack([cm.potential, cm.cost, cm.path_layer, cm.obstacle_layer, cm.known]).astype(np.float32)


def write_cost_map(cm: CostMap, out: Path, scale: int, trajectory: np.ndarray, planned: np.ndarray | None) -> None:
    """Write the cost map in the format ``out``'s suffix names."""
    suffix = out.suffix.lower()
    if suffix not in OUT_KINDS:
        raise NavvizError(f"{out}: unknown output kind; use one of {', '.join(OUT_KINDS)}")
    out.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".png":
        rgb = render_cost_map(cm, scale, trajectory_xy_m=trajectory, planned_xy_m=planned)
        ok, buf = cv2.imencode(".png", rgb[:, :, ::-1])
        atomic_write_bytes(out, buf.tobytes())
    elif suffix == ".npy":
        np.save(out, cost_map_layers(cm))
    elif suffix in (".pgm", ".yaml"):
        save_ros_map(cm, out.with_suffix(""))
    else:
        cost_map_mesh(cm).export(out)


def planner_direction(session: Session, args: argparse.Namespace) -> Callable[[int], Direction | None]:
    """``frame -> direction`` for the planner: ``--plan`` if it names one, else the ``--fake``
    instruction, else the simulator's junction truth (the turn the human took), else any."""
    if args.plan not in ("auto", "none"):
        return lambda i: cast(Direction, args.plan)  # (argparse's choices: DIRECTIONS)
    if args.fake:
        return lambda i: cast(Direction, args.fake)
    return junction_directions(session)


def run_drive(session: Session, args: argparse.Namespace) -> int:
    if args.every < 1:
        raise NavvizError(f"--every must be >= 1, got {args.every}")
    from navviz.frame import FrameStages, Probe, score_drive
    from navviz.route.instruction import Offset

    stages = FrameStages.open(session)
    name, offset, direction = predictor_name(args), parse_offset(args.offset) or Offset(), planner_direction(session, args)
    rep = score_drive(stages, range(0, session.num_frames, args.every),
                      lambda i: Probe(name, fake=args.fake, offset=offset, centre=args.source, plan=direction(i)))
    summary = rep.summary()
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(f"{len(rep.frames)} frames of {session.name} ({'weak label' if args.real_path else 'model'} path)")
        print(f"  human trajectory NLL  5 m {summary['nll_5m']:.3f} (probability {summary['prob_5m']:.3f}), "
              f"10 m {summary['nll_10m']:.3f} (probability {summary['prob_10m']:.3f})")
        print(f"  planner deviation     5 m median {summary['dev_5m_median']:.2f} m (mean {summary['dev_5m_mean']:.2f}), "
              f"10 m median {summary['dev_10m_median']:.2f} m (mean {summary['dev_10m_mean']:.2f})")
        print(f"  planner clearance     clear in {summary['clear_share']:.1%} of frames, "
              f"closest {summary['min_clearance_m']:.2f} m to an obstacle cell; stops before an obstacle in "
              f"{summary['stop_share']:.1%}")
    return 0


def run_costmap(args: argparse.Namespace) -> int:
    session = Session.open(args.session)
    parse_offset(args.offset)  # fail on a bad --offset before loading anything
    if args.drive:
        return run_drive(session, args)
    if args.frame is None or args.out is None:
        raise NavvizError("costmap: give --frame K --out FILE, or --drive")
    _check_frame(session, args.frame)
    if Path(args.out).suffix.lower() not in OUT_KINDS:
        raise NavvizError(f"{args.out}: unknown output kind; use one of {', '.join(OUT_KINDS)}")
    products = frame_runner(session, args)(args.frame)
    cm, plan = products.cost_map, products.plan
    fut = products.inputs.future_vehicle_xy_m
    planned = None
    if plan is not None:
        planned = plan.xy_vehicle_m
        dev = path_deviation(plan.xy_vehicle_m, fut)
        stop = "" if plan.stop_m is None else f", stops at {plan.stop_m:.1f} m"
        print(f"planned ({products.probe.direction or 'any'}): cost {plan.cost:.2f}, clearance "
              f"{plan.min_clearance_m:.2f} m, {'clear' if plan.clear else 'NOT CLEAR'}{stop}, deviation from the "
              f"human path {dev[5.0]:.2f} m at 5 m, {dev[10.0]:.2f} m at 10 m")
    for d in (5, 10):
        nll = products.metrics[f"nll_{d}m"]
        print(f"human trajectory {d} m: NLL {nll:.3f}, probability {np.exp(-nll):.3f}")
    write_cost_map(cm, Path(args.out), args.scale, fut, planned)
    print(f"wrote {args.out}")
    return 0


def label_overlay(image: np.ndarray, path: np.ndarray, obstacle: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB: the image with path pixels tinted green and obstacle pixels red."""
    out = image.astype(np.float32)
    out[path] = 0.45 * out[path] + 0.55 * np.array([40, 230, 60])
    out[obstacle] = 0.55 * out[obstacle] + 0.45 * np.array([230, 40, 40])
    return np.round(out).astype(np.uint8)


def run_label_check(session: Session, cfg: LabelConfig, every: int) -> int:
    if every < 1:
        raise NavvizError(f"--every must be >= 1, got {every}")
    res = check_labels(session, range(0, session.num_frames, every), cfg)
    shares = res.per_frame_share[np.isfinite(res.per_frame_share)]
    print(f"{len(res.frames)} frames, {res.path_px} path pixels: {res.share:.2%} drivable (simulator truth); "
          f"worst frame {shares.min() if len(shares) else float('nan'):.2%}; "
          f"frames with a path {len(shares)}")
    if res.off_classes:
        print("path pixels on: " + ", ".join(f"{k} {v}" for k, v in sorted(res.off_classes.items(), key=lambda kv: -kv[1])))
    return 0


def run_label(args: argparse.Namespace) -> int:
    session = Session.open(args.session)
    cfg = LabelConfig(vehicle_width_m=args.width, max_distance_m=args.max_distance)
    if args.check:
        return run_label_check(session, cfg, args.every)
    if args.frame is None or args.out is None:
        raise NavvizError("label: give --frame K --out x.png, or --check")
    _check_frame(session, args.frame)
    lab = weak_label(session, args.frame, cfg)
    rgb = label_overlay(session.image(args.frame), lab.path_mask, lab.obstacle_mask)
    ok, buf = cv2.imencode(".png", rgb[:, :, ::-1])
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out, buf.tobytes())
    n = lab.path_mask.size
    print(f"path {lab.path_mask.sum()} px ({lab.path_mask.sum() / n:.1%}), obstacle {lab.obstacle_mask.sum()} px, "
          f"unknown {lab.unknown_mask.sum()} px")
    truth = session.truth_classes(args.frame)
    if truth is not None and lab.path_mask.any():
        print(f"drivable share of path pixels (simulator truth): {drivable_mask(truth)[lab.path_mask].mean():.2%}")
    print(f"wrote {out}")
    return 0
