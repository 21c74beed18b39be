"""``navviz align`` and ``navviz instruction``: the route stage from the shell."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any, Literal

import cv2
import numpy as np

from navviz.directions import DIRECTIONS
from navviz.errors import NavvizError
from navviz.route import (
    LEVELS,
    AlignSettings,
    InstructionConfig,
    Offset,
    Pin,
    align_session,
    alignment_quality,
    current_revision,
    frame_instruction,
    load_alignment,
    read_alignment,
    sample_offset,
    save_alignment,
)
from navviz.session import Session, atomic_write_bytes


def _pin(kind: Literal["pin", "break"]):  # noqa: ANN202
    def parse(text: str) -> Pin:
        try:
            i, j = (int(v) for v in text.split(":"))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected FRAME:ROUTE_INDEX, got {text!r}") from None
        return Pin(i, j, kind)
    return parse


def _levels_text(cfg: InstructionConfig) -> str:
    parts = [f"{name} {lo * 100:.0f}-{hi * 100:.0f} % = {cfg.level_range_m(name)[0]:.2f}-"
             f"{cfg.level_range_m(name)[1]:.2f} m" for name, (lo, hi) in LEVELS.items()]
    return (f"Offset levels (fraction of the {cfg.size_px} px image, {cfg.extent_m:g} m wide): "
            + "; ".join(parts) + ".")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("align", help="DTW-align a drive to its drawn route (with pins) and save it",
                       description="Exact DTW alignment of the drive's poses to the route points, with hand "
                       "pins and break pins; writes alignment.json (atomic, new revision, history kept) and "
                       "prints the along-track error when the session has simulator truth.")
    p.add_argument("session", help="session folder")
    p.add_argument("--pin", action="append", type=_pin("pin"), default=[], metavar="I:J",
                   help="frame I matches route point J (repeatable)")
    p.add_argument("--break", dest="breaks", action="append", type=_pin("break"), default=[], metavar="I:J",
                   help="frame I starts a new piece at route point J, e.g. a revisited stretch (repeatable)")
    p.add_argument("--keep-pins", action="store_true",
                   help="keep the saved alignment's pins (the default; kept for old scripts)")
    p.add_argument("--drop-pins", action="store_true",
                   help="start from no pins: the saved alignment's hand pins are dropped (says how many)")
    p.add_argument("--spacing", type=float, default=2.0, metavar="M", help="route point spacing, metres (2)")
    p.add_argument("--source", choices=("pose", "gps"), default="pose", help="trajectory: precise poses or GPS")
    p.add_argument("--fixed-start", action="store_true", help="the drive starts at the route's first point")
    p.add_argument("--fixed-end", action="store_true", help="the drive ends at the route's last point")
    p.add_argument("--dry-run", action="store_true", help="do not save")
    p.add_argument("--keep-revision", action="store_true",
                   help="never prune this revision from alignment.history/ (which keeps the newest 100)")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.set_defaults(func=run_align)

    cfg = InstructionConfig()
    p = sub.add_parser("instruction", help="render one frame's navigation instruction (real, offset or fake)",
                       description="Render the navigation instruction of one frame: a heading-up crop of the "
                       "map around the pose or GPS fix with the route ahead drawn.",
                       epilog=_levels_text(cfg))
    p.add_argument("session", help="session folder")
    p.add_argument("--frame", type=int, required=True, metavar="K")
    p.add_argument("--source", choices=("pose", "gps", "gps_only"), default="pose",
                   help="crop centre: precise pose, GPS, or gps_only (the GPS fix and track heading, no alignment)")
    p.add_argument("--style", choices=("ahead", "whole"), default=cfg.style,
                   help="ahead: the route from the aligned point on (what the shipped weights know); whole: the "
                   "whole route with start and goal, placed by the condition's pose only (default %(default)s)")
    p.add_argument("--offset", default=None, metavar="LAT,LON,YAW",
                   help="localization error: metres left, metres ahead, degrees CCW")
    p.add_argument("--level", choices=tuple(LEVELS), default=None, help="random offset of a paper level")
    p.add_argument("--seed", type=int, default=0, help="seed of the --level offset")
    p.add_argument("--fake", choices=DIRECTIONS, default=None, help="fake instruction")
    p.add_argument("--size", type=int, default=cfg.size_px, help=f"output size, px ({cfg.size_px})")
    p.add_argument("--extent", type=float, default=cfg.extent_m, help=f"crop side, metres ({cfg.extent_m:g})")
    p.add_argument("--out", required=True, help="output PNG")
    p.set_defaults(func=run_instruction)


def quality_of(session: Session, alignment) -> dict | None:  # noqa: ANN001
    """Along-track quality against the simulator truth, or None without truth."""
    if session.truth_route_s_m is None:
        return None
    yaw = session.pose_at_frames()[:, 3]
    return alignment_quality(alignment.s_m, np.asarray(session.truth_route_s_m), alignment.heading_rad, yaw).to_dict()


def _refuse_duplicate_frames(pins: list[Pin]) -> None:
    seen: dict[int, Pin] = {}
    for p in pins:
        if p.frame in seen:
            q = seen[p.frame]
            raise NavvizError(f"frame {p.frame} is pinned twice ({q.kind} {q.frame}:{q.route_index} and "
                              f"{p.kind} {p.frame}:{p.route_index}); give one --pin/--break per frame")
        seen[p.frame] = p


def run_align(args: argparse.Namespace) -> int:
    session = Session.open(args.session)
    _refuse_duplicate_frames(list(args.pin) + list(args.breaks))
    settings = AlignSettings(spacing_m=args.spacing, free_start=not args.fixed_start, free_end=not args.fixed_end,
                             source=args.source)
    pins = list(args.pin) + list(args.breaks)
    revision = current_revision(session.folder)
    if args.keep_pins and args.drop_pins:
        raise NavvizError("give either --keep-pins or --drop-pins, not both")
    saved = read_alignment(session.folder)
    saved_pins = tuple(saved[0].pins) if saved else ()
    given = {p.frame for p in pins}
    kept = [p for p in saved_pins if p.frame not in given]
    dropped = len(kept) if args.drop_pins else 0
    if not args.drop_pins:  # hand pins saved from the page are kept unless asked (history has them too)
        pins += kept
    t0 = time.perf_counter()
    al = align_session(session, tuple(pins), settings)
    solve_s = time.perf_counter() - t0
    new_rev = None if args.dry_run else save_alignment(session.folder, al, expected_revision=revision,
                                                       keep=args.keep_revision)
    out: dict[str, Any] = {"session": str(session.folder), "frames": al.num_frames, "pins": [p.to_dict() for p in al.pins],
           "settings": settings.to_dict(), "cost_m": al.cost_m, "solve_s": round(solve_s, 4),
           "revision": new_rev, "quality": quality_of(session, al), "saved_pins_dropped": dropped}
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"{session.name}: {al.num_frames} frames aligned in {solve_s * 1000:.0f} ms, "
          f"{len(al.pins)} pins, DTW cost {al.cost_m:.1f} m")
    if dropped:
        print(f"  dropped {dropped} saved pin{'s' if dropped != 1 else ''} (--drop-pins; "
              f"alignment.history/ keeps the revision that had them)")
    elif kept:
        print(f"  kept {len(kept)} saved pin{'s' if len(kept) != 1 else ''} (--drop-pins to start without)")
    print("  not saved (--dry-run)" if new_rev is None else f"  saved {session.folder / 'alignment.json'} "
          f"revision {new_rev}")
    q = out["quality"]
    if q is not None:
        print(f"  along-track error: mean {q['mean_m']:.2f} m, p95 {q['p95_m']:.2f} m, max {q['max_m']:.2f} m")
        print(f"  within 2 / 5 / 10 m: {q['within_2m_pct']:.2f} / {q['within_5m_pct']:.2f} / "
              f"{q['within_10m_pct']:.2f} % of frames; heading flipped: {q['heading_flipped_pct']:.2f} %")
    return 0


def _parse_offset(text: str) -> Offset:
    try:
        lat, lon, yaw = (float(v) for v in text.split(","))
    except ValueError:
        raise NavvizError(f"--offset: expected LAT,LON,YAW (metres, metres, degrees), got {text!r}") from None
    if not all(np.isfinite([lat, lon, yaw])) or max(abs(lat), abs(lon)) > MAX_OFFSET_M:
        raise NavvizError(f"--offset: expected finite metres within +-{MAX_OFFSET_M:g} and degrees, got {text!r}")
    return Offset(lat, lon, float(np.deg2rad(yaw)))


MAX_OFFSET_M = 1000.0  # a localization error beyond a kilometre is a typo
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


def run_instruction(args: argparse.Namespace) -> int:
    session = Session.open(args.session)
    cfg = InstructionConfig(size_px=args.size, extent_m=args.extent, style=args.style)
    if args.offset is not None and args.level is not None:
        raise NavvizError("give either --offset or --level, not both")
    offset = _parse_offset(args.offset) if args.offset else None
    if args.level is not None:
        offset = sample_offset(args.level, np.random.default_rng(args.seed), cfg)
    out = Path(args.out)
    if out.suffix.lower() not in IMAGE_SUFFIXES:
        raise NavvizError(f"{out}: unknown image kind; use one of {', '.join(IMAGE_SUFFIXES)}")
    if not 0 <= args.frame < session.num_frames:
        raise NavvizError(f"{session.folder}: --frame {args.frame} outside 0..{session.num_frames - 1}")
    alignment, rev = load_alignment(session.folder)
    inst = frame_instruction(session, alignment, args.frame, cfg, source=args.source, offset=offset, fake=args.fake)
    ok, buf = cv2.imencode(out.suffix.lower(), np.ascontiguousarray(inst.image[:, :, ::-1]))
    if not ok:
        raise NavvizError(f"{out}: could not encode the image")
    atomic_write_bytes(out, buf.tobytes())
    what = f"fake {args.fake}" if args.fake else "real"
    off = "" if offset is None else (f", offset {offset.lateral_m:+.2f} m left, {offset.longitudinal_m:+.2f} m ahead, "
                                     f"{np.rad2deg(offset.yaw_rad):+.1f} deg")
    jn = "" if inst.junction is None else f", turn at a junction {inst.junction.distance_m:.1f} m ahead"
    print(f"{out}: frame {args.frame} ({what}, {args.source}{off}{jn}); alignment revision {rev}, "
          f"s = {alignment.s_m[args.frame]:.1f} m")
    print(_levels_text(cfg))
    return 0
