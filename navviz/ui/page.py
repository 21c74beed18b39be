"""One browser tab: its state, its panels, its refresher and player.

``Page`` is built in viser's ``on_client_connect``; the page state is per tab, so two tabs
can review different frames and edit the same session's alignment independently (a save
from one makes the other's next save report a conflict).

Speed (issue 6: <= 50 ms from a control change to the views, >= 20 frames/s playback):

- ``navviz.frame.run_frame`` keeps each part of recent frames in the session's
  ``FrameCache`` (a probe change re-reads no sensor data, a late weak label recomputes only
  the metrics), and results are kept per (session, alignment version, frame, probe, label
  state), so going back recomputes nothing;
- a redraw re-encodes and resends only the views whose inputs changed (``Shown``);
- during playback the next frame is computed on a worker thread while the current one is
  drawn and sent (``_prefetch``), so compute and push overlap on the two cores. During
  playback the label worker (lowest CPU priority) is asked for the label of the frame
  ``LABEL_LEAD_FRAMES`` ahead, so the shown frames carry their metrics when the CPU allows.
"""

from __future__ import annotations

import copy
import logging
import threading
import time
from collections import OrderedDict
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from navviz.errors import NavvizError
from navviz.frame import Predictors
from navviz.frame.run import CpuLaps
from navviz.labels import PathLabel
from navviz.session import Session
from navviz.ui import editor, route_edit
from navviz.ui import study as study_core
from navviz.ui.labelcache import LabelCache
from navviz.ui.mapview import MapCanvas
from navviz.ui.meter import Meter
from navviz.ui.panels import drive as drive_panel
from navviz.ui.panels import editor as editor_panel
from navviz.ui.panels import probing, record, scene, sessions, study, timeline, views
from navviz.ui.panels import route_editor as route_panel
from navviz.ui.panels.common import Shown, send_now
from navviz.ui.pipeline import DriveContext, FrameResult, Probe, compute_frame
from navviz.ui.sessions import resolve_session
from navviz.ui.state import AppState, Player, Refresher

log = logging.getLogger(__name__)


@dataclass
class PanelHandles:
    sessions: sessions.Handles
    timeline: timeline.Handles
    probing: probing.Handles
    views: views.Handles
    scene: scene.Handles
    editor: editor_panel.Handles
    record: record.Handles
    study: study.Handles
    route_editor: route_panel.Handles | None = None


class Page:
    """A connected tab: builds the panels, opens the first session, redraws on change."""

    def __init__(self, client: Any, sessions_root: Path, session_name: str | None, predictors: Predictors,
                 live: record.Live | None = None, meter: Meter | None = None) -> None:
        self.client = client
        self.live = live or record.Live()
        self.predictors = predictors
        self.state = AppState(Path(sessions_root), probe=Probe(variant=predictors.default()))
        self.canvas: MapCanvas | None = None
        self.labels: LabelCache | None = None
        self._results: OrderedDict[tuple, FrameResult] = OrderedDict()  # per result_key
        self._pending: dict[tuple, Future] = {}  # results being computed ahead (playback)
        self._cache_lock = threading.Lock()
        self._compute_lock = threading.Lock()  # one compute at a time (the stages keep state)
        self._prefetcher = ThreadPoolExecutor(1, thread_name_prefix="navviz-prefetch")
        self.shown = Shown()
        self.last_result: FrameResult | None = None
        self.meter = meter or Meter()  # timings, for the bench (the page only reports to it)
        self._closed = False
        self._drive_shown = False  # the views show a drive (cleared when a broken one is chosen)
        self.problem: str | None = None  # the last redraw's error, shown in the page (None: drew fine)
        self._draw_lock = threading.Lock()
        self.route_draft: route_edit.RouteDraft | None = None  # the route editor's draft of the open session
        if session_name:
            self.open_session(self.state, session_name, notify=False)
        rng = np.random.default_rng()
        self._junctions: tuple = (None, [])  # (ctx serial, version) and its junctions
        view_handles = views.build(client, self.state)
        self.h = PanelHandles(
            sessions.build(client, self.state, self.open_session),
            timeline.build(client, self.state),
            probing.build(client, self.state, predictors.names(), rng),
            view_handles,
            scene.build(client, self.state, self.on_ground_click),
            editor_panel.build(client, self.state),
            record.build(client, self.state, self.live),
            study.build(client, view_handles.panel, self.state, self.start_scan, self.download),
        )
        self.h.route_editor = route_panel.build(client, self.state, route_panel.Hooks(lambda: self.route_draft,
                                                self.reopen_after_route_save), self.on_ground_click)
        self.drive = drive_panel.build(client, self.state, predictors)  # Drive mode: the closed loop, live
        scene.chase_view(client)
        self.refresher = Refresher(self.state, self.draw, self.meter)
        self.player = Player(self.state, self.refresher, self.camera_rate_hz)
        self.state.set()  # first draw

    # -- actions (called from callbacks: they change the state only) --------------------
    def open_session(self, state: AppState, name: str, notify: bool = True) -> None:
        """Open ``name`` inside the sessions root; a broken one leaves an error in the page."""
        try:
            folder = resolve_session(state.sessions_root, name)
            ctx = DriveContext.open(Session.open(folder), self.predictors, save=True)
        except (NavvizError, OSError, ValueError) as exc:
            state.set(session_name=name, ctx=None, error=str(exc), playing=False)
            if notify:
                self.client.add_notification("Cannot open session", str(exc), color="red", auto_close_seconds=10)
            return
        labels = LabelCache(ctx.session, self._label_ready)
        canvas = MapCanvas(ctx.session.map_image, ctx.session.manifest.georef, ctx.rp.xy_m, ctx.pose_xyzyaw[:, :2],
                           ctx.session.gps_enu_m)
        with state.lock:
            if hasattr(self, "h"):
                study.stop(self.h.study)
                self.h.study.scanner = None
            if self.labels is not None:
                self.labels.stop()
            self.canvas, self.labels = canvas, labels
            self.route_draft = _carry_draft_settings(self.route_draft, route_edit.RouteDraft.of_session(ctx.session))
            with self._cache_lock:
                self._results.clear()
                self._pending.clear()
            state.set(session_name=name, ctx=ctx, error=None, frame=0, playing=False, edit=editor.fresh_edit(ctx))

    def start_scan(self) -> None:
        """Scan the drive with the current probe (the Study tab's lists and plot)."""
        with self.state.lock:
            ctx, probe = self.state.ctx, self.state.probe
        if ctx is None:
            return
        study.stop(self.h.study)
        frames = study_core.scan_frames(ctx.session.num_frames)
        step = max(1, len(frames) // 20)
        self.h.study.scanner = study_core.DriveScan(
            ctx, probe, frames, self._compute_lock,
            lambda done, total: self.state.set() if done % step == 0 or done == total else None)

    def download(self, key: str) -> None:
        """Send the session's alignment, route or newest recording to this tab as a download."""
        ctx = self.state.ctx
        got = study.file_bytes(ctx.session.folder, key) if ctx is not None else None
        if got is None:
            self.client.add_notification("Nothing to download", f"this session has no {key} file yet", color="yellow",
                                         auto_close_seconds=6)
            return
        self.client.send_file_download(*got, save_immediately=True)

    def junctions(self, ctx: DriveContext) -> list:
        """The drive's junctions (made once per opened session and alignment)."""
        key = (ctx.serial, ctx.version)
        if self._junctions[0] != key:
            self._junctions = (key, study_core.junctions(ctx))
        return self._junctions[1]

    def _label_ready(self, frame: int) -> None:
        """The weak label of ``frame`` was computed: redraw if the page still shows it."""
        if self.state.frame == frame:
            self.state.set()

    def on_ground_click(self, x_m: float, y_m: float, shift: bool = True) -> None:
        """A click on the ground map (vehicle frame metres): edit the route while the route
        editor is on (the user opted into click editing), else, on a shift+click only, select
        a frame or choose a route point (a plain click is the user orbiting the view)."""
        draft = self.route_draft
        if draft is not None and draft.enabled:
            route_panel.ground_click(self.state, draft, x_m, y_m)
            return
        if shift:
            editor.ground_click(self.state, x_m, y_m, self.client)

    def reopen_after_route_save(self) -> None:
        """A new route was saved and aligned: open the session again (new route points,
        map layers, alignment), on the same frame."""
        with self.state.lock:
            frame, name = self.state.frame, self.state.session_name
            message = self.route_draft.message if self.route_draft is not None else ""
        if name is None:  # (a route is saved only from an opened session)
            return
        self.open_session(self.state, name)
        with self.state.lock:
            if self.route_draft is not None:
                self.route_draft.message = message
            n = self.state.ctx.session.num_frames if self.state.ctx is not None else 1
            self.state.set(frame=min(frame, n - 1))

    def camera_rate_hz(self) -> float:
        ctx = self.state.ctx
        return float(ctx.session.manifest.rates_hz.get("camera", 10.0)) if ctx else 10.0

    # -- the one redraw ---------------------------------------------------------------
    KEEP_FRAMES = 8  # frame inputs and results kept (a few frames back and forth, a few probes)

    @staticmethod
    def result_key(ctx: DriveContext, frame: int, probe: Probe, label_state: str) -> tuple:
        return (ctx.serial, ctx.version, frame, probe, label_state)

    LABEL_LEAD_FRAMES = 3  # during playback, the label worker works this many frames ahead

    def _label(self, frame: int, playing: bool, recording: bool = False) -> tuple[PathLabel | None, str | None, str]:
        """(label, its error, "known" | "failed" | "pending") of ``frame``: while recording,
        always (computed now: a recording carries every frame's metrics); while playing, if
        computed, the worker being asked for a frame ahead (it is on its way there); else queued."""
        if self.labels is None:
            return None, None, "pending"
        if recording:
            label = self.labels.compute_now(frame)
        elif playing:
            label = self.labels.peek(frame)
            ctx = self.state.ctx
            if ctx is not None:
                ahead = self.LABEL_LEAD_FRAMES * self.player.step(recording=False)  # (in frames shown)
                self.labels.want(min(frame + ahead, ctx.session.num_frames - 1))
        else:
            label = self.labels.get(frame)
        error = self.labels.error(frame)
        return label, error, "known" if label is not None else "failed" if error else "pending"

    def _compute(self, ctx: DriveContext, frame: int, probe: Probe, label: PathLabel | None, error: str | None,
                 key: tuple) -> FrameResult:
        with self._compute_lock:
            with self._cache_lock:
                hit = self._results.get(key)
            if hit is not None:
                return hit
            res = compute_frame(ctx, frame, probe, label)
            if error is not None:
                res = replace(res, label_error=error)
            self.meter.computed(res.cpu_ms)
            with self._cache_lock:
                self._results[key] = res
                while len(self._results) > self.KEEP_FRAMES:
                    self._results.popitem(last=False)
            return res

    def result(self, state: AppState) -> FrameResult | None:
        """The current frame's result (cached on frame, probe and alignment version)."""
        ctx = state.ctx
        if ctx is None:
            return None
        label, error, known = self._label(state.frame, state.playing, state.recording)
        key = self.result_key(ctx, state.frame, state.probe, known)
        with self._cache_lock:
            hit = self._results.get(key)
            if hit is not None:
                self._results.move_to_end(key)
                return hit
            pending = self._pending.get(key)
        if pending is not None:
            try:
                res = pending.result()
                self.meter.prefetch_hit()
                return res
            except Exception:  # noqa: BLE001 - computed again below, where the error reaches the page
                pass
        return self._compute(ctx, state.frame, state.probe, label, error, key)

    def _prefetch(self, state: AppState) -> None:
        """While playing: compute the next frame shown on the worker while this one is pushed."""
        ctx, nxt = state.ctx, state.frame + self.player.step(state.speed, state.recording)
        if ctx is None or nxt >= ctx.session.num_frames:
            return
        if state.recording and self.labels is not None and not self.labels.has(nxt):
            return  # computed with its label on the refresher when it is shown
        label, error, known = self._label(nxt, playing=True)
        key = self.result_key(ctx, nxt, state.probe, known)
        with self._cache_lock:
            if key in self._results or key in self._pending:
                return
            for k in [k for k, f in self._pending.items() if f.done()]:
                del self._pending[k]

            def job() -> FrameResult:
                try:
                    return self._compute(ctx, nxt, state.probe, label, error, key)
                finally:
                    with self._cache_lock:
                        self._pending.pop(key, None)

            self._pending[key] = self._prefetcher.submit(job)

    def draw(self, state: AppState) -> None:
        """Recompute through the core and push the views that changed (runs on the refresher
        thread). Any exception is shown in the page and the tab keeps working: the next
        change (a step, a probe) draws again."""
        with state.lock:
            state = copy.copy(state)  # a snapshot: callbacks may change the live state meanwhile
            state.edit = copy.copy(state.edit)
        with self._draw_lock:
            if self._closed:  # the tab went away (a label or playback may still ask for a redraw)
                return
            problem = None
            try:
                res = self.result(state)
            except Exception as exc:  # noqa: BLE001 - shown in the page; the tab goes on
                problem, res = self._problem(state, "compute", exc), None
            try:
                self._push(state, res, problem)
            except Exception as exc:  # noqa: BLE001 - shown in the page; the tab goes on
                self.shown.forget()  # a view may not have been sent: push them all next time
                self._show_problem(self._problem(state, "draw", exc))

    def _problem(self, state: AppState, stage: str, exc: BaseException) -> str:
        """The one-line message of a failed redraw (the traceback goes to the server log)."""
        if not isinstance(exc, NavvizError):
            log.error("navviz: %s of frame %d failed", stage, state.frame, exc_info=exc)
        return f"frame {state.frame} could not be drawn ({stage}): {type(exc).__name__}: {exc}"

    def _show_problem(self, problem: str | None) -> None:
        """Show (or clear, with None) a redraw's problem in the page, and notify it once."""
        if problem != self.problem and problem is not None:
            self.client.add_notification("Could not draw this frame", problem, color="red", auto_close_seconds=10)
        self.problem = problem
        self.h.sessions.status.content = "" if problem is None else f"**⚠ {problem}**"

    def _push(self, state: AppState, res: FrameResult | None, problem: str | None) -> None:
        if res is not None and state.playing:
            self._prefetch(state)
        t_push = time.perf_counter()
        laps = CpuLaps()
        cpu, lap = laps.ms, laps.lap

        # Two groups, the panels and 2D views first, flushed on their own: the browser applies a
        # batch of GUI messages at once, where a batch that touches the 3D scene waits for the
        # next animation frame and its render (tens of ms in software WebGL), so the camera
        # image is painted without waiting for the scene (docs/web-tool.md).
        with self.client.atomic():
            sessions.update(self.h.sessions, state)
            timeline.update(self.h.timeline, state)
            probing.update(self.h.probing, state)
            editor_panel.update(self.h.editor, state)
            self._show_problem(problem)
            lap("panels")
            if res is not None and self.canvas is not None:
                views.update(self.h.views, state, res, self.canvas, self.shown)
                lap("views")
            elif state.ctx is None and self._drive_shown:  # a broken session: clear the old drive
                views.clear(self.h.views, self.shown)
            elif problem is not None:
                self.h.views.metrics.content = f"**⚠ {problem}**"
            if state.ctx is not None:
                study.update(self.h.study, state, self.junctions(state.ctx))
            record.update(self.h.record, state, res, self.live)
            if state.ctx is None and not state.recording and self.state.recording:
                self.state.set(recording=False)
            lap("record")
        send_now(self.client)
        with self.client.atomic():
            if self.h.route_editor is not None:
                route_panel.update(self.client, self.h.route_editor, state, self.route_draft)
            if res is not None and self.canvas is not None:
                scene.update(self.client, self.h.scene, state, res, self.canvas, self.shown)
                self._drive_shown = True
                lap("scene")
            elif state.ctx is None and self._drive_shown:
                scene.clear(self.h.scene, self.shown)
                self._drive_shown = False
        lap("send")  # leaving atomic(): the messages are handed to the websocket thread
        self.last_result = res
        self.meter.push(1000.0 * (time.perf_counter() - t_push), cpu)

    def close(self) -> None:
        self._closed = True  # (no lock: close may run on the server's event loop, which a draw may wait on)
        self.player.stop()
        self.refresher.stop()
        self._prefetcher.shutdown(wait=False, cancel_futures=True)
        drive_panel.stop(self.drive)
        study.stop(self.h.study)
        if self.labels is not None:
            self.labels.stop()
        if self.h.record.recorder is not None:
            self.h.record.recorder.close()


def _carry_draft_settings(old: route_edit.RouteDraft | None, new: route_edit.RouteDraft) -> route_edit.RouteDraft:
    """A fresh draft keeps the editor's switches (editing on, mode, snapping) across a reopen."""
    if old is not None:
        new.enabled, new.mode, new.snap = old.enabled, old.mode, old.snap
    return new
