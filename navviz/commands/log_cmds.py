"""``navviz export-rrd``: a logged drive, with what the model makes of it, to Rerun."""

from __future__ import annotations

import argparse
import math
import time

from navviz.directions import DIRECTIONS
from navviz.errors import NavvizError
from navviz.log.live import DEFAULT_CONNECT_URL


def _frames(text: str) -> tuple[int, int]:
    try:
        a, b = text.split(":")
        return int(a or 0), int(b) if b else 2**62
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected A:B (frame range, B exclusive), got {text!r}") from None


def _offset(text: str) -> tuple[float, float, float]:
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        vals = []
    if len(vals) not in (2, 3) or not all(math.isfinite(v) for v in vals) or max(abs(vals[0]), abs(vals[1])) > 1000:
        raise argparse.ArgumentTypeError(f"expected LAT_M,LON_M[,YAW_DEG] finite (metres within +-1000), got {text!r}")
    lat, lon, yaw_deg = (*vals, 0.0)[:3]
    return lat, lon, math.radians(yaw_deg)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "export-rrd", help="export a drive (camera, laser, poses, instruction, prediction, cost map) to Rerun",
        description="Log a session to a Rerun .rrd file, or serve it live to the web viewer bundled with "
        "rerun-sdk (on 127.0.0.1). Runs each frame through the installed stages: instruction, model "
        "prediction, weak label, cost map and planned path, per-frame metrics.")
    p.add_argument("session", help="session folder")
    p.add_argument("--out", help="the .rrd file to write (the same as rerun's --save)")
    p.add_argument("--frames", type=_frames, default=None, metavar="A:B", help="frame range, B exclusive (default: all)")
    p.add_argument("--variant", default=None,
                   help="model variant (basic, rand_navi, rand_per...), a .safetensors checkpoint, or 'geometric' "
                   "for the baseline "
                   "(default: the default variant if its weights are shipped)")
    p.add_argument("--offset", type=_offset, default=(0.0, 0.0, 0.0), metavar="LAT_M,LON_M[,YAW_DEG]",
                   help="shift the instruction's GPS position: metres left, metres ahead, degrees CCW")
    p.add_argument("--fake", choices=DIRECTIONS, default=None,
                   help="inject this fake instruction on every frame")
    p.add_argument("--source", choices=("gps", "pose"), default="gps",
                   help="centre the instruction on the noisy GPS (default, as in the paper) or the precise pose")
    p.add_argument("--laser-stride", type=int, default=1, metavar="K", help="log every K-th laser point")
    p.add_argument("--mesh-every", type=int, default=1, metavar="K", help="log the 3D cost-map mesh every K-th frame")
    p.add_argument("--mesh-stride", type=int, default=3, metavar="K",
                   help="log the 3D cost-map mesh on every K-th grid row and column (1: full, ~0.9 MB a frame)")
    p.add_argument("--sensors-only", action="store_true", help="log the recorded streams only (no stages)")
    p.add_argument("--no-map-3d", action="store_true", help="do not lay the map image on the 3D ground")
    p.add_argument("--summary", action="store_true", help="print the entity tree of the written file")
    # rerun's standard script options (--headless --connect --serve --url --save --stdout), as
    # every rerun example takes them; --serve here binds 127.0.0.1 only (see navviz.log.live)
    rr_opts = p.add_argument_group("rerun options (rerun's standard script arguments)")
    _rerun_script_args(rr_opts)
    p.add_argument("--serve-for", type=float, default=0.0, metavar="S",
                   help="with --serve: stop after S seconds (default 0: until Ctrl-C)")
    p.add_argument("--grpc-port", type=int, default=None, help="with --serve: gRPC port (default: a free one)")
    p.add_argument("--web-port", type=int, default=None, help="with --serve: web viewer port (default: a free one)")
    p.add_argument("--server-memory-limit", default="512MiB",
                   help="with --serve: cap on the server's replay buffer (oldest data dropped beyond it)")
    p.set_defaults(func=run_export)


def _config(args: argparse.Namespace):  # noqa: ANN202
    from navviz.log.stages import ExportConfig

    return ExportConfig(frames=args.frames, variant=args.variant, offset_m_rad=args.offset, fake=args.fake,
                        source=args.source, laser_stride=args.laser_stride, mesh_every=args.mesh_every,
                        mesh_stride=args.mesh_stride,
                        products=not args.sensors_only, map_in_3d=not args.no_map_3d)


def _rerun_script_args(group: argparse._ArgumentGroup) -> None:
    """rerun's ``script_add_args`` (the arguments of every rerun script), on ``group``."""
    import rerun as rr

    rr.script_add_args(group)  # type: ignore[arg-type]  # it only calls add_argument, which a group has




def sinks_of(args: argparse.Namespace) -> tuple[str | None, str | None]:
    """(.rrd path, gRPC URL) from rerun's script options: ``--save``/``--out`` a file, and/or
    ``--connect`` (to ``--url``, default a native viewer on this machine) to stream into a
    running viewer (or one behind an SSH tunnel). ``--serve`` is handled by the caller."""
    if args.stdout:
        raise NavvizError("export-rrd: --stdout is not supported; use --save FILE or --connect")
    if args.out is not None and args.save is not None and args.out != args.save:
        raise NavvizError("export-rrd: --out and --save name two files; give one")
    path = args.out if args.out is not None else args.save
    url = args.url if args.url is not None else (DEFAULT_CONNECT_URL if args.connect else None)
    if url is not None and not url.startswith(("rerun://", "rerun+http://", "rerun+https://")):
        raise NavvizError(f"export-rrd: --url {url!r}: expected rerun+http://HOST:PORT/proxy")
    if args.serve and (path is not None or url is not None):
        raise NavvizError("export-rrd: --serve starts its own viewer; give it without --save/--out/--connect")
    if not args.serve and path is None and url is None:
        raise NavvizError("export-rrd: give --save FILE (or --out FILE), --connect [--url URL], or --serve")
    return path, url


def run_export(args: argparse.Namespace) -> int:
    from navviz.log.export import export_session

    path, url = sinks_of(args)
    config = _config(args)
    if args.serve:
        return _serve(args, config)
    res = export_session(args.session, path, config, grpc_url=url, progress=True)
    _report(res, url)
    if args.summary and res.path is not None:
        from navviz.log.readback import entity_tree, read_rrd

        print(entity_tree(read_rrd(res.path)))
    return 0


def _report(res, url: str | None = None) -> None:  # noqa: ANN001
    where = " and ".join(str(w) for w in (res.path, url) if w is not None) or "the live viewer"
    print(f"wrote {res.frames} frames to {where} in {res.seconds:.1f} s (path model: {res.variant or 'none'})")
    if res.missing:
        print(f"not logged (not found): {', '.join(res.missing)}")


def _serve(args: argparse.Namespace, config) -> int:  # noqa: ANN001
    from navviz.log.export import export_session
    from navviz.log.live import LiveViewer

    with LiveViewer.start(args.grpc_port, args.web_port, args.server_memory_limit) as viewer:
        print(f"live viewer: {viewer.web_url}  (gRPC {viewer.grpc_url}, replay buffer {viewer.server_memory_limit})",
              flush=True)
        _report(export_session(args.session, None, config, grpc_url=viewer.grpc_url, progress=True))
        deadline = time.monotonic() + args.serve_for if args.serve_for > 0 else math.inf
        try:
            while time.monotonic() < deadline and viewer.alive():
                time.sleep(0.2)
        except KeyboardInterrupt:
            pass
    return 0
