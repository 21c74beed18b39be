"""``navviz info`` and ``navviz validate``: look at a logged drive."""

from __future__ import annotations

import argparse
import json
import sys

from navviz.errors import NavvizError
from navviz.session import Session, summary, validate
from navviz.session.stale import stale_text


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("info", help="summarise a session: frames, duration, km, sensors, rates",
                       description="Summarise a logged drive (frames, duration, km driven, sensors, rates, provenance).")
    p.add_argument("session", help="session folder, e.g. sessions/demo")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.set_defaults(func=run_info)
    p = sub.add_parser("validate", help="check every file of a session; exit 1 if broken",
                       description="Check a session deeply (timestamps, NaNs, counts, every JPEG). "
                       "Prints one line per problem and exits 1 if there is any.")
    p.add_argument("session", help="session folder")
    p.add_argument("--decode-every", type=int, default=0, metavar="K",
                   help="also fully decode every K-th image (0: markers only, fast)")
    p.set_defaults(func=run_validate)


def run_info(args: argparse.Namespace) -> int:
    info = summary(Session.open(args.session))
    if args.json:
        print(json.dumps(info, indent=1))
        return 0
    s = info["sensors"]
    print(f"{info['name']}  ({info['folder']}, schema v{info['schema_version']})")
    print(f"  frames     {info['frames']}  over {info['duration_s']:.1f} s, {info['km_driven']:.3f} km driven")
    print(f"  camera     {s['camera']['image_hw'][1]}x{s['camera']['image_hw'][0]} at {s['camera']['rate_hz']:g} Hz")
    print(f"  laser      {s['laser']['points_per_scan']:.0f} points/scan at {s['laser']['rate_hz']:g} Hz")
    print(f"  pose       {s['precise_pose']['count']} precise poses at {s['precise_pose']['rate_hz']:g} Hz")
    print(f"  gps        {s['gps']['count']} fixes at {s['gps']['rate_hz']:g} Hz")
    prov = info["provenance"]
    print(f"  provenance {prov['kind']}: {prov['generator']} {json.dumps(prov['params'])}")
    stale = stale_text(args.session)
    al = "none saved (computed on first use)" if not info["alignment"]["saved"] else "saved, current"
    print(f"  alignment  {'STALE: ' + stale if stale else al}")
    return 0


def run_validate(args: argparse.Namespace) -> int:
    from navviz.route.store import validate_alignment

    if args.decode_every < 0:
        raise NavvizError(f"--decode-every must be >= 0, got {args.decode_every}")
    problems = validate(args.session, decode_every=args.decode_every)
    if not problems:
        problems = validate_alignment(args.session)
    for p in problems[:20]:
        print(f"error: {p}", file=sys.stderr)
    if len(problems) > 20:
        print(f"... and {len(problems) - 20} more problems", file=sys.stderr)
    if problems:
        return 1
    print(f"{args.session}: ok")
    return 0
