"""The alignment editor panel: pin / break / remove at the current frame, undo / redo,
save (with conflict detection) and reload; what the last re-solve moved. Shortcuts: P pin,
B break, Ctrl+Z undo, Ctrl+Shift+Z redo."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from navviz.errors import NavvizError
from navviz.session.stale import stale_text
from navviz.ui import editor
from navviz.ui.panels.common import echo, from_user
from navviz.ui.state import CLICK_MODES, AppState, clamp_int


@dataclass
class Handles:
    click_mode: Any
    route_index: Any
    pin: Any
    brk: Any
    remove: Any
    undo: Any
    redo: Any
    save: Any
    reload: Any
    info: Any


def build(client: Any, state: AppState) -> Handles:
    gui = client.gui
    with gui.add_folder("Alignment editor", order=3, expand_by_default=True):
        mode = gui.add_dropdown("Shift+click on 3D map", CLICK_MODES, initial_value=state.click_mode,
                                hint="a plain click only orbits the view; a chosen route point waits for Pin")
        ridx = gui.add_number("Route point", 0, step=1, min=0, hint="index of the route point to pin to")
        pin = gui.add_button("Pin frame → route point")
        brk = gui.add_button("Break here (revisit)")
        remove = gui.add_button("Remove pin at frame")
        undo = gui.add_button("Undo")
        redo = gui.add_button("Redo")
        save = gui.add_button("Save alignment")
        reload = gui.add_button("Reload saved")
        info = gui.add_markdown("")
    h = Handles(mode, ridx, pin, brk, remove, undo, redo, save, reload, info)

    def guarded(fn: Any) -> Any:
        def cb(event: Any) -> None:
            try:
                fn()
            except NavvizError as exc:
                with state.lock:
                    state.edit.message = str(exc)
                state.set()
                if event.client is not None:
                    event.client.add_notification("Alignment editor", str(exc), color="red", auto_close_seconds=8)
        return cb

    mode.on_update(from_user(lambda _: state.set(**({"click_mode": mode.value} if mode.value in CLICK_MODES else {}))))

    @ridx.on_update
    @from_user
    def _(_: Any) -> None:
        with state.lock:  # within the route (a browser may send any number)
            last = len(state.ctx.rp.xy_m) - 1 if state.ctx is not None else 0
            chosen = clamp_int(ridx.value, 0, last)
            state.set(selected_route_index=chosen)
        if chosen == ridx.value:  # (else the redraw pushes the clamped one)
            echo(ridx)  # a redraw's push may have crossed this edit in the browser

    actions = {
        "pin": guarded(lambda: editor.pin(state, state.frame, target_route_index(state), "pin")),
        "break": guarded(lambda: editor.pin(state, state.frame, target_route_index(state), "break")),
        "undo": guarded(lambda: editor.undo(state)),
        "redo": guarded(lambda: editor.redo(state)),
    }
    pin.on_click(actions["pin"])
    brk.on_click(actions["break"])
    remove.on_click(guarded(lambda: editor.remove_pin(state, state.frame)))
    undo.on_click(actions["undo"])
    redo.on_click(actions["redo"])
    reload.on_click(guarded(lambda: editor.reload(state)))
    # the editor's shortcuts, as in any editor (viser's command palette lists them)
    for name, key, modifier, action in (("pin the frame", "P", None, "pin"), ("break here", "B", None, "break"),
                                        ("undo", "Z", "cmd/ctrl", "undo"), ("redo", "Z", "cmd/ctrl+shift", "redo")):
        gui.add_command(f"alignment editor: {name}", hotkey=key, modifier=modifier).on_trigger(actions[action])

    @save.on_click
    def _(event: Any) -> None:
        try:
            ok, msg = editor.save(state)
        except NavvizError as exc:
            ok, msg = False, str(exc)
        if event.client is not None:
            event.client.add_notification("Saved" if ok else "Not saved", msg, color="green" if ok else "red",
                                          auto_close_seconds=8 if ok else None)

    return h


def target_route_index(state: AppState) -> int:
    """The route point a pin goes to: the one the user chose, else the frame's aligned one."""
    with state.lock:
        if state.selected_route_index is not None:
            return int(state.selected_route_index)
        return int(state.ctx.alignment.route_index[state.frame]) if state.ctx else 0


def update(h: Handles, state: AppState) -> None:
    ctx, e = state.ctx, state.edit
    if ctx is None:
        h.info.content = ""
        return
    aligned = int(ctx.alignment.route_index[state.frame])
    h.route_index.max = len(ctx.rp.xy_m) - 1
    h.route_index.value = target_route_index(state)
    h.click_mode.value = state.click_mode
    pins = ", ".join(f"{p.frame}→{p.route_index}{' (break)' if p.kind == 'break' else ''}" for p in e.pins[:12])
    moved = ""
    if e.moved_frames is not None and len(e.moved_frames):
        mf, mm = np.asarray(e.moved_frames), np.asarray(e.moved_m)
        moved = (f"\n\nmoved frames {int(mf.min())}–{int(mf.max())} ({len(mf)}), by up to {mm.max():.1f} m "
                 f"(mean {mm.mean():.1f} m)")
    rev = "computed on open, not saved yet" if ctx.revision is None else f"revision {ctx.revision}"
    stale = stale_text(ctx.session.folder)
    h.info.content = (
        (f"**Stale:** {stale} · shown: a fresh solve with the pins that still fit\n\n" if stale else "") +
        f"frame {state.frame} → route point **{aligned}** (s = {float(ctx.alignment.s_m[state.frame]):.1f} m)\n\n"
        f"pins: {pins or 'none'}{' …' if len(e.pins) > 12 else ''}\n\n"
        f"{rev}{' · **unsaved edits**' if e.dirty else ''} · undo {len(e.undo)} / redo {len(e.redo)}\n\n"
        f"{e.message}{moved}"
    )
