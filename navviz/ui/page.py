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
  drawn and sent (``_prefetch``), so compute and push overlap on the two cores. The weak
  label is not computed during playback (``LabelCache.peek``) and is when playback stops.
"""

from __future__ import annotations

import copy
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
from navviz.labels import PathLabel
from navviz.session import Session
from navviz.ui import editor, route_edit
from navviz.ui.labelcache import LabelCache
from navviz.ui.mapview import MapCanvas
from navviz.ui.meter import Meter
from navviz.ui.panels import editor as editor_panel
from navviz.ui.panels import probing, record, scene, sessions, timeline, views
from navviz.ui.panels import route_editor as route_panel
from navviz.ui.panels.common import Shown
from navviz.ui.pipeline import DriveContext, FrameResult, Probe, compute_frame
from navviz.ui.sessions import resolve_session
from navviz.ui.state import AppState, Player, Refresher


@dataclass
class PanelHandles:
    sessions: sessions.Handles
    timeline: timeline.Handles
    probing: probing.Handles
    views: views.Handles
    scene: scene.Handles
    editor: editor_panel.Handles
    record: record.Handles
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
        self._draw_lock = threading.Lock()
        self.route_draft: route_edit.RouteDraft | None = None  # the route editor's draft of the open session
        if session_name:
            self.open_session(self.state, session_name, notify=False)
        rng = np.random.default_rng()
        self.h = PanelHandles(
            sessions.build(client, self.state, self.open_session),
            timeline.build(client, self.state),
            probing.build(client, self.state, predictors.names(), rng),
            views.build(client, self.state),
            scene.build(client, self.state, self.on_ground_click),
            editor_panel.build(client, self.state),
            record.build(client, self.state, self.live),
        )
        self.h.route_editor = route_panel.build(client, self.state, route_panel.Hooks(lambda: self.route_draft,
                                                self.reopen_after_route_save), self.on_ground_click)
        client.camera.up_direction = (0.0, 0.0, 1.0)
        client.camera.position = (-14.0, 0.0, 11.0)
        client.camera.look_at = (10.0, 0.0, 0.0)
        self.refresher = Refresher(self.state, self.draw, self.meter)
        self.player = Player(self.state, self.refresher, self.camera_rate_hz)
        self.state.set()  # first draw

    # -- actions (called from callbacks: they change the state only) --------------------
    def open_session(self, state: AppState, name: str, notify: bool = True) -> None:
        """Open ``name`` inside the sessions root; a broken one leaves an error in the page."""
        try:
            folder = resolve_session(state.sessions_root, name)
            ctx = DriveContext.open(Session.open(folder), self.predictors)
        except (NavvizError, OSError, ValueError) as exc:
            state.set(session_name=name, ctx=None, error=str(exc), playing=False)
            if notify:
                self.client.add_notification("Cannot open session", str(exc), color="red", auto_close_seconds=10)
            return
        labels = LabelCache(ctx.session, self._label_ready)
        canvas = MapCanvas(ctx.session.map_image, ctx.session.manifest.georef, ctx.rp.xy_m, ctx.pose_xyzyaw[:, :2],
                           ctx.session.gps_enu_m)
        with state.lock:
            if self.labels is not None:
                self.labels.stop()
            self.canvas, self.labels = canvas, labels
            self.route_draft = _carry_draft_settings(self.route_draft, route_edit.RouteDraft.of_session(ctx.session))
            with self._cache_lock:
                self._results.clear()
                self._pending.clear()
            state.set(session_name=name, ctx=ctx, error=None, frame=0, playing=False, edit=editor.fresh_edit(ctx))

    def _label_ready(self, frame: int) -> None:
        """The weak label of ``frame`` was computed: redraw if the page still shows it."""
        if self.state.frame == frame:
            self.state.set()

    def on_ground_click(self, x_m: float, y_m: float) -> None:
        """A click on the ground map (vehicle frame metres): edit the route while the route
        editor is on, else select a frame or pin."""
        draft = self.route_draft
        if draft is not None and draft.enabled:
            route_panel.ground_click(self.state, draft, x_m, y_m)
            return
        editor.ground_click(self.state, x_m, y_m, self.client)

    def reopen_after_route_save(self) -> None:
        """A new route was saved and aligned: open the session again (new route points,
        map layers, alignment), on the same frame."""
        with self.state.lock:
            frame, name = self.state.frame, self.state.session_name
            message = self.route_draft.message if self.route_draft is not None else ""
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

    def _label(self, frame: int, playing: bool) -> tuple[PathLabel | None, str | None, str]:
        """(label, its error, "known" | "failed" | "pending") of ``frame``; during playback
        the label is not asked for (only taken when already computed)."""
        if self.labels is None:
            return None, None, "pending"
        label = self.labels.peek(frame) if playing else self.labels.get(frame)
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
        label, error, known = self._label(state.frame, state.playing)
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
            except NavvizError:
                pass  # computed again below, where the error reaches the page
        return self._compute(ctx, state.frame, state.probe, label, error, key)

    def _prefetch(self, state: AppState) -> None:
        """While playing: compute the next frame on the worker while this one is pushed."""
        ctx, nxt = state.ctx, state.frame + 1
        if ctx is None or nxt >= ctx.session.num_frames:
            return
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
        """Recompute through the core and push the views that changed (runs on the refresher thread)."""
        with state.lock:
            state = copy.copy(state)  # a snapshot: callbacks may change the live state meanwhile
            state.edit = copy.copy(state.edit)
        with self._draw_lock:
            if self._closed:  # the tab went away (a label or playback may still ask for a redraw)
                return
            try:
                res = self.result(state)
            except NavvizError as exc:
                state.error, res = str(exc), None
            if res is not None and state.playing:
                self._prefetch(state)
            t_push = time.perf_counter()
            cpu: dict[str, float] = {}
            c = time.thread_time()

            def lap(part: str) -> None:
                nonlocal c
                now = time.thread_time()
                cpu[part] = 1000.0 * (now - c)
                c = now

            try:
                with self.client.atomic():
                    sessions.update(self.h.sessions, state)
                    timeline.update(self.h.timeline, state)
                    probing.update(self.h.probing, state)
                    editor_panel.update(self.h.editor, state)
                    if self.h.route_editor is not None:
                        route_panel.update(self.client, self.h.route_editor, state, self.route_draft)
                    lap("panels")
                    if res is not None and self.canvas is not None:
                        views.update(self.h.views, state, res, self.canvas, self.shown)
                        lap("views")
                        scene.update(self.client, self.h.scene, state, res, self.canvas, self.shown)
                        lap("scene")
                    record.update(self.h.record, state, res, self.live)
                    lap("record")
            except BaseException:
                self.shown.forget()  # a view may not have been sent: push them all next time
                raise
            lap("send")  # leaving atomic(): the messages are handed to the websocket thread
            self.last_result = res
            self.meter.push(1000.0 * (time.perf_counter() - t_push), cpu)

    def close(self) -> None:
        self._closed = True  # (no lock: close may run on the server's event loop, which a draw may wait on)
        self.player.stop()
        self.refresher.stop()
        self._prefetcher.shutdown(wait=False, cancel_futures=True)
        if self.labels is not None:
            self.labels.stop()
        if self.h.record.recorder is not None:
            self.h.record.recorder.close()


def _carry_draft_settings(old: route_edit.RouteDraft | None, new: route_edit.RouteDraft) -> route_edit.RouteDraft:
    """A fresh draft keeps the editor's switches (editing on, mode, snapping) across a reopen."""
    if old is not None:
        new.enabled, new.mode, new.snap = old.enabled, old.mode, old.snap
    return new
