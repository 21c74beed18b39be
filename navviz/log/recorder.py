"""Recording what a web-tool user sees and does, for the UI's record toggle.

``SessionRecorder.start(session)`` opens ``<session>/recordings/<UTC time>.rrd`` (and, given a
``LiveViewer``, streams to it too), logs the drive's static streams once, then records each
shown frame (``frame``) and each user action (``event``). viser runs callbacks on a thread
pool and rerun's time is per thread, so every call takes a lock and sets the time of the
frame it belongs to: an event lands at the frame the user was looking at.
"""

from __future__ import annotations

import threading
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import rerun as rr

from navviz.atomic import commit_file, partial_path
from navviz.errors import NavvizError
from navviz.log import streams as S
from navviz.log.live import LiveViewer
from navviz.log.recording import LoggedFrame, close_recording, log_frame, log_session_static, new_recording
from navviz.session import Session

RECORDINGS_DIR = "recordings"


def default_recording_path(session: Session) -> Path:
    """``<session>/recordings/<YYYYmmdd-HHMMSS>.rrd`` (UTC), not yet existing."""
    stem = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    folder = session.folder / RECORDINGS_DIR
    path, k = folder / f"{stem}.rrd", 1
    while path.exists():
        path, k = folder / f"{stem}-{k}.rrd", k + 1
    return path


def with_cost_mesh(products: LoggedFrame) -> LoggedFrame:
    """``products`` with the 3D cost-map mesh filled in from its cost map (the page computes
    the cost map, not the mesh)."""
    if products.cost_map is None or products.cost_mesh is not None:
        return products
    from navviz.costmap import cost_map_mesh

    return replace(products, cost_mesh=cost_map_mesh(products.cost_map))


class SessionRecorder:
    """A thread-safe recording of one web-tool session over one drive."""

    def __init__(self, rec: rr.RecordingStream, session: Session, path: Path | None) -> None:
        self.rec, self.session, self.path = rec, session, path
        self._lock = threading.Lock()
        self._frame = 0
        self._epoch = S.time_is_epoch(float(session.frame_stamp_s[0]))
        self._closed = False

    @classmethod
    def start(cls, session: Session, path: Path | str | None = "default", live: LiveViewer | None = None,
              route_xy_m: Any = None, alignment_xy_m: Any = None, frame: int = 0) -> SessionRecorder:
        """Start recording to ``path`` ("default": ``default_recording_path``; None: live only)
        at ``frame``, the one the user is looking at (where "recording_started" lands)."""
        rrd = default_recording_path(session) if path == "default" else (None if path is None else Path(path))
        if rrd is not None and rrd.is_dir():
            raise NavvizError(f"{rrd}: is a folder; give an .rrd file path")
        # written to a hidden partial beside ``rrd``, renamed to it at close (navviz.atomic)
        rec = new_recording(f"{session.name} (web tool)", rrd_path=None if rrd is None else partial_path(rrd),
                            grpc_url=None if live is None else live.grpc_url, log_time=True)
        log_session_static(rec, session, route_xy_m, alignment_xy_m)
        recorder = cls(rec, session, rrd)
        recorder._frame = int(frame)
        recorder.event("recording_started", session=session.name)
        return recorder

    def _at(self, frame: int) -> None:
        S.set_frame_time(self.rec, frame, float(self.session.frame_stamp_s[frame]), self._epoch)

    def frame(self, frame: int, products: LoggedFrame | None = None) -> None:
        """Record frame ``frame`` as shown, with what the page computed for it."""
        with self._lock:
            if self._closed:
                return
            self._frame = int(frame)
            log_frame(self.rec, self.session, self._frame, with_cost_mesh(products or LoggedFrame()),
                      epoch=self._epoch)

    def variant(self, frame: int, name: str, path_prob: Any, instruction_rgb: Any = None,
                metrics: dict[str, float] | None = None) -> None:
        """One variant's (model x instruction) prediction of frame ``frame`` under
        ``variants/<name>/``: switches of model and compare mode then sit on one timeline in
        one recording (Rerun does not sync timelines across recordings)."""
        import numpy as np

        base = f"variants/{name}"
        with self._lock:
            if self._closed:
                return
            self._at(int(frame))
            p = np.clip(np.asarray(path_prob, np.float32), 0.0, 1.0)
            self.rec.log(f"{base}/path_prob", rr.Image(np.round(p * 255).astype(np.uint8)))
            if instruction_rgb is not None:
                self.rec.log(f"{base}/instruction", rr.Image(np.asarray(instruction_rgb, np.uint8)))
            if metrics:
                S.log_metrics(self.rec, metrics, prefix=f"{base}/metrics")

    def event(self, kind: str, frame: int | None = None, **fields: Any) -> None:
        """Record a user action (see ``streams.log_event``) at ``frame`` (default: the last shown)."""
        with self._lock:
            if self._closed:
                return
            self._at(self._frame if frame is None else int(frame))
            S.log_event(self.rec, kind, **fields)

    def static(self, route_xy_m: Any = None, alignment_xy_m: Any = None) -> None:
        """Re-log the route points / DTW links (after the user re-solved the alignment)."""
        with self._lock:
            if self._closed:
                return
            if route_xy_m is not None:
                S.log_route_points(self.rec, route_xy_m, self.session.manifest.georef.origin_lat_lon)
            if alignment_xy_m is not None:
                S.log_dtw_links(self.rec, self.session.pose_at_frames()[:, :2], alignment_xy_m)

    def close(self) -> Path | None:
        """Stop recording; returns the .rrd written (None when live only). Idempotent."""
        with self._lock:
            if not self._closed:
                self._closed = True
                self._at(self._frame)
                S.log_event(self.rec, "recording_stopped")
                close_recording(self.rec)
                if self.path is not None:
                    commit_file(partial_path(self.path), self.path)
        return self.path
