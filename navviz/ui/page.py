"""One browser tab: its state, its panels, its refresher and player.

``Page`` is built in viser's ``on_client_connect``; the page state is per tab, so two tabs
can review different frames and edit the same session's alignment independently (a save
from one makes the other's next save report a conflict).
"""

from __future__ import annotations

import copy
import threading
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from navviz.errors import NavvizError
from navviz.session import Session
from navviz.ui import editor
from navviz.ui.labelcache import LabelCache
from navviz.ui.mapview import MapCanvas
from navviz.ui.panels import editor as editor_panel
from navviz.ui.panels import probing, record, scene, sessions, timeline, views
from navviz.ui.pipeline import DriveContext, FrameResult, Probe, compute_frame
from navviz.ui.seams import Predictors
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


class Page:
    """A connected tab: builds the panels, opens the first session, redraws on change."""

    def __init__(self, client: Any, sessions_root: Path, session_name: str | None, predictors: Predictors,
                 live: record.Live | None = None) -> None:
        self.client = client
        self.live = live or record.Live()
        self.predictors = predictors
        self.state = AppState(Path(sessions_root), probe=Probe(variant=predictors.default()))
        self.canvas: MapCanvas | None = None
        self.labels: LabelCache | None = None
        self._cache: tuple[tuple, FrameResult] | None = None
        self.last_result: FrameResult | None = None
        self.push_ms: deque[float] = deque(maxlen=2000)  # drawing + sending the views, per redraw
        self._draw_lock = threading.Lock()
        if session_name:
            self.open_session(self.state, session_name, notify=False)
        rng = np.random.default_rng()
        self.h = PanelHandles(
            sessions.build(client, self.state, self.open_session),
            timeline.build(client, self.state),
            probing.build(client, self.state, predictors.variants(), rng),
            views.build(client, self.state),
            scene.build(client, self.state, self.on_ground_click),
            editor_panel.build(client, self.state),
            record.build(client, self.state, self.live),
        )
        client.camera.up_direction = (0.0, 0.0, 1.0)
        client.camera.position = (-14.0, 0.0, 11.0)
        client.camera.look_at = (10.0, 0.0, 0.0)
        self.refresher = Refresher(self.state, self.draw)
        self.player = Player(self.state, self.refresher, self.camera_rate_hz)
        self.state.set()  # first draw

    # -- actions (called from callbacks: they change the state only) --------------------
    def open_session(self, state: AppState, name: str, notify: bool = True) -> None:
        """Open ``name`` inside the sessions root; a broken one leaves an error in the page."""
        try:
            folder = resolve_session(state.sessions_root, name)
            ctx = DriveContext.open(Session.open(folder))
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
            self._cache = None
            state.set(session_name=name, ctx=ctx, error=None, frame=0, playing=False, edit=editor.fresh_edit(ctx))

    def _label_ready(self, frame: int) -> None:
        """The weak label of ``frame`` was computed: redraw if the page still shows it."""
        if self.state.frame == frame:
            self.state.set()

    def on_ground_click(self, x_m: float, y_m: float) -> None:
        """A click on the ground map (vehicle frame metres): select a frame or pin."""
        editor.ground_click(self.state, x_m, y_m, self.client)

    def camera_rate_hz(self) -> float:
        ctx = self.state.ctx
        return float(ctx.session.manifest.rates_hz.get("camera", 10.0)) if ctx else 10.0

    # -- the one redraw ---------------------------------------------------------------
    def result(self, state: AppState) -> FrameResult | None:
        """The current frame's result (cached on frame, probe and alignment version)."""
        ctx = state.ctx
        if ctx is None:
            return None
        real = None
        if self.labels is not None:
            real = self.labels.peek(state.frame) if state.playing else self.labels.get(state.frame)
        key = (id(ctx.session), ctx.version, state.frame, state.probe, real is not None)
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        res = compute_frame(ctx, state.frame, state.probe, self.predictors, real)
        self._cache = (key, res)
        return res

    def draw(self, state: AppState) -> None:
        """Recompute through the core and push every view (runs on the refresher thread)."""
        with state.lock:
            state = copy.copy(state)  # a snapshot: callbacks may change the live state meanwhile
            state.edit = copy.copy(state.edit)
        with self._draw_lock:
            try:
                res = self.result(state)
            except NavvizError as exc:
                state.error, res = str(exc), None
            t_push = time.perf_counter()
            with self.client.atomic():
                sessions.update(self.h.sessions, state)
                timeline.update(self.h.timeline, state)
                probing.update(self.h.probing, state)
                editor_panel.update(self.h.editor, state)
                if res is not None and self.canvas is not None:
                    views.update(self.h.views, state, res, self.canvas)
                    scene.update(self.client, self.h.scene, state, res, self.canvas)
                record.update(self.h.record, state, res, self.live)
            self.last_result = res
            self.push_ms.append(1000.0 * (time.perf_counter() - t_push))

    def close(self) -> None:
        self.player.stop()
        self.refresher.stop()
        if self.labels is not None:
            self.labels.stop()
        if self.h.record.recorder is not None:
            self.h.record.recorder.close()
