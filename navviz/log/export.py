"""Export a whole drive to an ``.rrd`` file (or a live viewer), streaming frame by frame.

The recording gets its sink before the first log call, so every chunk goes to the file (or
the live server) as the batcher flushes it, and every ``flush_every`` frames the export waits
for the sink to catch up (without that, logging outruns the writer and its queue grows with
the drive: +80 MB over the 500-frame demo) and collects garbage (the cost-map meshes hold
reference cycles: +0.2 MB a frame until the cyclic GC runs). Memory then stays flat
(``bench/bench_rrd.py`` measures it).
"""

from __future__ import annotations

import contextlib
import gc
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import rerun as rr
from tqdm import tqdm

from navviz.atomic import partial_file
from navviz.drive.record import DriveStreams
from navviz.log import streams as S
from navviz.log.drive_streams import log_drive_frame
from navviz.log.recording import close_recording, log_frame, log_session_static, new_recording
from navviz.log.stages import DriveStages, ExportConfig
from navviz.session import Session


@dataclass(frozen=True)
class ExportResult:
    """What an export wrote: ``frames`` logged, to ``path`` (None when live), in ``seconds``;
    ``missing`` names what could not be loaded (the default model's weights; its path streams
    are absent); ``variant`` the model (or "geometric") that predicted the path, None if none did."""

    path: Path | None
    frames: int
    seconds: float
    missing: tuple[str, ...]
    variant: str | None


def log_drive(
    rec: rr.RecordingStream,
    session: Session,
    config: ExportConfig | None = None,
    progress: bool | Callable[[int, int], None] = False,
) -> tuple[int, DriveStages]:
    """Log ``session`` (static streams, then every frame of ``config.frame_range``) into ``rec``.

    ``progress``: True for a tqdm bar, or a callback ``(done, total)``. Returns the number of
    frames logged and the loaded stages.
    """
    config = config or ExportConfig()
    stages = DriveStages.load(session, config)
    fs = stages.frame_stages
    rp_xy = None if fs is None else fs.route_points.xy_m
    al_xy = None if fs is None else fs.alignment.xy_m
    log_session_static(rec, session, rp_xy, al_xy, map_in_3d=config.map_in_3d)
    frames = config.frame_range(session.num_frames)
    epoch = S.time_is_epoch(float(session.frame_stamp_s[0]))
    S.set_frame_time(rec, frames[0], float(session.frame_stamp_s[frames[0]]), epoch)
    rec.send_property("export", rr.AnyValues(
        session=session.name, frames=f"{frames.start}:{frames.stop}", variant=stages.variant or "none",
        fake=config.fake or "none", source=config.source, offset_m_rad=list(config.offset_m_rad),
        missing_stages=",".join(stages.missing) or "none"))
    S.log_event(rec, "export_started", session=session.name, frames=f"{frames.start}:{frames.stop}",
                variant=stages.variant or "none", fake=config.fake or "none",
                offset=",".join(f"{v:g}" for v in config.offset_m_rad))
    bar = tqdm(total=len(frames), unit="frame", desc=f"export {session.name}") if progress is True else None
    drive = DriveStreams.open(session.folder)  # a closed-loop run (navviz drive): its decisions too
    try:
        for k, i in enumerate(frames):
            products = stages.products(i, with_mesh=(k % config.mesh_every == 0))
            log_frame(rec, session, i, products, laser_stride=config.laser_stride, epoch=epoch,
                      mesh_stride=config.mesh_stride)
            if drive is not None:
                log_drive_frame(rec, drive, i)
            if (k + 1) % config.flush_every == 0:
                rec.flush()  # back-pressure: logging can outrun the file writer, whose queue then grows
                gc.collect()  # the stages' trimesh meshes hold reference cycles: free them as we go
            if bar is not None:
                bar.update(1)
            elif callable(progress):
                progress(k + 1, len(frames))
    finally:
        if bar is not None:
            bar.close()
    return len(frames), stages


def export_session(
    session_folder: Path | str,
    out: Path | str | None,
    config: ExportConfig | None = None,
    *,
    grpc_url: str | None = None,
    progress: bool | Callable[[int, int], None] = False,
) -> ExportResult:
    """Export a session to ``out`` (.rrd) and/or stream it to the live server ``grpc_url``."""
    t0 = time.perf_counter()
    config = config or ExportConfig()
    session = Session.open(session_folder)
    # the .rrd is written beside ``out`` and renamed over it once complete (a kill keeps the old one)
    with contextlib.ExitStack() as stack:
        partial = None if out is None else stack.enter_context(partial_file(Path(out)))
        rec = new_recording(session.name, rrd_path=partial, grpc_url=grpc_url)
        try:
            n, stages = log_drive(rec, session, config, progress)
        finally:
            close_recording(rec)
    return ExportResult(None if out is None else Path(out), n, time.perf_counter() - t0,
                        tuple(stages.missing), stages.variant)
