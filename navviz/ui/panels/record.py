"""Recording to Rerun: a toggle that logs what the page shows to ``<session>/recordings/*.rrd``
(through ``navviz.log.SessionRecorder``), and a button that opens a live Rerun viewer."""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from navviz.log.live import LiveViewer
from navviz.log.recorder import SessionRecorder
from navviz.log.recording import LoggedFrame
from navviz.ui.panels.common import from_user
from navviz.ui.pipeline import FrameResult
from navviz.ui.state import AppState


@dataclass
class Live:
    """The one live viewer of the app (shared by every tab; started on demand)."""

    viewer: LiveViewer | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)

    def get(self) -> LiveViewer:
        with self.lock:
            if self.viewer is None:
                self.viewer = LiveViewer.start()
            return self.viewer


@dataclass
class Handles:
    toggle: Any
    live: Any
    info: Any
    recorder: SessionRecorder | None = None
    last_path: Path | None = None


def build(client: Any, state: AppState, live: Live) -> Handles:
    gui = client.gui
    with gui.add_folder("Record (Rerun)", order=4):
        toggle = gui.add_checkbox("Record to .rrd", False, hint="logs every shown frame to <session>/recordings/")
        live_btn = gui.add_button("Open live viewer")
        info = gui.add_markdown("")
    h = Handles(toggle, live_btn, info)
    toggle.on_update(from_user(lambda _: state.set(recording=bool(toggle.value))))

    @live_btn.on_click
    def _(event: Any) -> None:
        try:
            viewer = live.get()
        except Exception as exc:  # noqa: BLE001 - shown to the user, the page keeps running
            event.client.add_notification("Live viewer", f"could not start: {exc}", color="red")
            return
        h.info.content = f"Live viewer: [{viewer.web_url}]({viewer.web_url}) (recordings started from now on stream to it)"

    return h


def update(h: Handles, state: AppState, res: FrameResult | None, live: Live) -> None:
    """Start / stop the recorder to match the toggle and log the shown frame."""
    h.toggle.value = state.recording
    if state.recording and h.recorder is None and state.ctx is not None:
        h.recorder = SessionRecorder.start(state.ctx.session, live=live.viewer,
                                           route_xy_m=state.ctx.rp.xy_m, alignment_xy_m=state.ctx.alignment.xy_m)
        h.info.content = f"recording to `{h.recorder.path}`"
    elif not state.recording and h.recorder is not None:
        h.last_path = h.recorder.close()
        h.recorder = None
        h.info.content = f"saved `{h.last_path}`"
    if h.recorder is not None and res is not None:
        h.recorder.frame(res.frame, products(res))


def products(res: FrameResult) -> LoggedFrame:
    """What the page computed for a frame, in navviz.log's terms."""
    return LoggedFrame(
        instruction_rgb=res.instructions[0], fake=None if res.sources[0] == "route" else res.sources[0],
        instruction_xy_m=res.instruction_center_xy_m, path_prob=res.path_probs[0], path_mask=res.real_mask,
        cost_map=res.cost_map, human_future_xy_vehicle_m=res.future_vehicle_xy_m,
        planned_xy_vehicle_m=res.planned_vehicle_xy_m, metrics=dict(res.metrics),
    )
