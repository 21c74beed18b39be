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


@dataclass(frozen=True)
class ExternalViewer:
    """A viewer the user already runs (rerun's ``--connect`` / ``--url``: a native viewer, or
    one behind an SSH tunnel): recordings stream to ``grpc_url``; navviz does not own it."""

    grpc_url: str

    @property
    def web_url(self) -> str:
        return self.grpc_url

    def close(self) -> None:
        pass  # not ours to stop


@dataclass
class Live:
    """The one live viewer of the app (shared by every tab): the user's own (``connect_url``),
    or one navviz starts on demand on 127.0.0.1."""

    viewer: LiveViewer | ExternalViewer | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)
    connect_url: str | None = None

    def __post_init__(self) -> None:
        if self.connect_url is not None and self.viewer is None:
            self.viewer = ExternalViewer(self.connect_url)

    def get(self) -> LiveViewer | ExternalViewer:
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
    logged: dict[str, Any] = field(default_factory=dict)  # the probe and pins last logged as events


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
    if state.recording and state.ctx is None:  # nothing to record: say so instead of doing nothing
        state.recording = False  # (the draw's snapshot; the live state is turned off by the page)
        h.info.content = "**Nothing to record:** no session is open (choose a drive that opens)."
    h.toggle.value = state.recording
    if state.recording and h.recorder is None and state.ctx is not None:
        h.recorder = SessionRecorder.start(state.ctx.session, live=live.viewer,  # type: ignore[arg-type]  # (only its grpc_url)
                                           route_xy_m=state.ctx.rp.xy_m,
                                           alignment_xy_m=state.ctx.alignment.xy_m, frame=state.frame)
        h.logged = {"probe": state.probe, "pins": tuple(state.edit.pins)}  # the state it starts from
        h.recorder.event("probe", **probe_fields(state.probe))
        h.info.content = f"recording to `{h.recorder.path}`"
    elif not state.recording and h.recorder is not None:
        h.last_path = h.recorder.close()
        h.recorder = None
        h.info.content = f"saved `{h.last_path}`"
    if h.recorder is not None:
        log_changes(h, h.recorder, state)
    if h.recorder is not None and res is not None:
        h.recorder.frame(res.frame, products(res))
        log_variants(h.recorder, state, res)


def log_variants(rec: SessionRecorder, state: AppState, res: FrameResult) -> None:
    """Each prediction shown (the probed one, and the three fakes in compare mode) under
    ``variants/<model>/<instruction>/``: a model switch or compare lands in the same recording."""
    for k, source in enumerate(res.sources):
        name = f"{state.probe.variant}/{source}"
        rec.variant(res.frame, name, res.path_probs[k], res.instructions[k],
                           dict(res.metrics) if k == 0 else None)


def probe_fields(probe: Any) -> dict[str, Any]:
    return {"instruction": probe.source, "lateral_m": probe.lateral_m, "longitudinal_m": probe.longitudinal_m,
            "heading_deg": probe.heading_deg, "variant": probe.variant, "compare": probe.compare}


def log_changes(h: Handles, rec: SessionRecorder, state: AppState) -> None:
    """Log a probe change or a pin edit as an event at the frame where the user made it."""
    if state.probe != h.logged.get("probe"):
        rec.event("probe_changed", frame=state.frame, **probe_fields(state.probe))
        h.logged["probe"] = state.probe
    pins = tuple(state.edit.pins)
    old = h.logged.get("pins", ())
    if pins != old:
        added = [p for p in pins if p not in old]
        removed = [p for p in old if p not in pins]
        fmt_pins = lambda ps: ";".join(f"{p.frame}:{p.route_index}:{p.kind}" for p in ps) or "-"  # noqa: E731
        rec.event("pins_changed", frame=state.frame, added=fmt_pins(added), removed=fmt_pins(removed),
                         pins=len(pins), note=state.edit.message or "-")
        h.logged["pins"] = pins


def products(res: FrameResult) -> LoggedFrame:
    """What the page computed for a frame, in navviz.log's terms."""
    return LoggedFrame(
        instruction_rgb=res.instructions[0], fake=None if res.sources[0] == "route" else res.sources[0],
        instruction_xy_m=res.instruction_center_xy_m, path_prob=res.path_probs[0], path_mask=res.real_mask,
        cost_map=res.cost_map, human_future_xy_vehicle_m=res.future_vehicle_xy_m,
        planned_xy_vehicle_m=res.planned_vehicle_xy_m, metrics=dict(res.metrics),
    )
