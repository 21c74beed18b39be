"""The alignment editor's actions: pin, break, remove, undo / redo, save, reload.

Each action runs under the page's state lock and swaps in a new alignment; the route
stage's ``Aligner`` re-solves only the DTW blocks that a pin touches. The page shows
which frames moved along the route and by how much. Saving goes through the route
stage's store with the revision the edit started from, so a save from another tab in
between is reported as a conflict and never silently overwritten.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from navviz.geometry import T_world_vehicle
from navviz.route import Aligner, Alignment
from navviz.route.align import PinKind
from navviz.ui import seams
from navviz.ui.pipeline import DriveContext
from navviz.ui.state import AppState, EditState


def fresh_edit(ctx: DriveContext) -> EditState:
    """A clean edit state for a freshly opened (or reloaded) alignment."""
    pins = tuple(ctx.alignment.pins)
    return EditState(pins=pins, saved_pins=pins)


def _aligner(ctx: DriveContext) -> Aligner:
    """The page's incremental aligner (made on the first edit, kept in the context)."""
    if ctx.aligner is None:
        ctx.aligner = seams.make_aligner(ctx.session, ctx.alignment)
    return ctx.aligner


def _apply(state: AppState, new_pins: tuple, message: str) -> None:
    """Re-solve with ``new_pins``, record undo, report what moved."""
    ctx = state.ctx
    assert ctx is not None  # drawn and edited only while a session is open
    aligner = _aligner(ctx)
    old = ctx.alignment
    aligner.set_pins(new_pins)
    new = aligner.solve()
    state.edit.undo.append(old)
    state.edit.redo.clear()
    _swap(state, new, message, resolved=aligner.resolved_frames)


def _swap(state: AppState, new: Alignment, message: str, resolved: int | None = None) -> None:
    """Make ``new`` the current alignment and compute which frames moved and how far.

    The alignment goes in before the edit's fields: readers without the lock (the page's
    handlers, the tests) that see the new pins then also see the alignment made from them."""
    ctx, edit = state.ctx, state.edit
    assert ctx is not None  # drawn and edited only while a session is open
    old = ctx.alignment
    shift_m = np.abs(np.asarray(new.s_m) - np.asarray(old.s_m))
    moved = np.flatnonzero((np.asarray(old.route_index) != np.asarray(new.route_index)) | (shift_m > 0.01))
    state.set(ctx=ctx.with_alignment(new, ctx.revision))
    edit.moved_frames = moved
    edit.moved_m = shift_m[moved]
    extra = f", re-solved {resolved} frames" if resolved is not None else ""
    edit.message = f"{message}: {len(moved)} frames moved{extra}"
    edit.dirty = tuple(new.pins) != tuple(edit.saved_pins)  # undone back to the saved pins: nothing unsaved
    edit.pins = tuple(new.pins)
    state.set()


def pin(state: AppState, frame: int, route_index: int, kind: PinKind = "pin") -> None:
    """Pin ``frame`` to route point ``route_index`` (``kind`` "break" starts a new piece)."""
    with state.lock:
        if state.ctx is None:
            return
        P = seams.pin_type()
        pins = tuple(p for p in state.edit.pins if p.frame != frame) + (P(int(frame), int(route_index), kind),)
        _apply(state, tuple(sorted(pins)), f"{kind} frame {frame} -> route point {route_index}")


def remove_pin(state: AppState, frame: int) -> None:
    """Remove the pin or break on ``frame`` (if any)."""
    with state.lock:
        if state.ctx is None or not any(p.frame == frame for p in state.edit.pins):
            return
        _apply(state, tuple(p for p in state.edit.pins if p.frame != frame), f"removed the pin on frame {frame}")


def undo(state: AppState) -> None:
    with state.lock:
        if state.ctx is None or not state.edit.undo:
            return
        prev = state.edit.undo.pop()
        state.edit.redo.append(state.ctx.alignment)
        _reset_aligner(state, prev)
        _swap(state, prev, "undo")


def redo(state: AppState) -> None:
    with state.lock:
        if state.ctx is None or not state.edit.redo:
            return
        nxt = state.edit.redo.pop()
        state.edit.undo.append(state.ctx.alignment)
        _reset_aligner(state, nxt)
        _swap(state, nxt, "redo")


def _reset_aligner(state: AppState, alignment: Alignment) -> None:
    if state.ctx is not None and state.ctx.aligner is not None:
        state.ctx.aligner.set_pins(tuple(alignment.pins))


def save(state: AppState) -> tuple[bool, str]:
    """Save the alignment; (False, why) on a conflict with another tab's save."""
    with state.lock:
        ctx = state.ctx
        if ctx is None:
            return False, "no session open"
        try:
            rev = seams.save_alignment(ctx.session.folder, ctx.alignment, ctx.revision)
        except seams.conflict_type() as exc:
            state.edit.message = f"NOT saved, conflict: {exc}"
            state.set()
            return False, str(exc)
        # the new revision first, then "clean": a reader that sees the edits saved (other
        # threads read without the lock) must also see the revision they were saved as
        state.set(ctx=ctx.with_alignment(ctx.alignment, rev))
        state.edit.saved_pins = tuple(ctx.alignment.pins)
        state.edit.message = f"saved revision {rev}"
        state.edit.dirty = False
        state.set()
        return True, state.edit.message


def reload(state: AppState) -> None:
    """Drop local edits and load the saved alignment (after a conflict)."""
    with state.lock:
        if state.ctx is None:
            return
        alignment, rev = seams.load_alignment(state.ctx.session)
        ctx = state.ctx.with_alignment(alignment, rev)
        ctx.aligner = None
        edit = fresh_edit(ctx)
        edit.message = f"reloaded revision {rev}"
        state.set(ctx=ctx, edit=edit)


def ground_click(state: AppState, x_m: float, y_m: float, client: Any = None) -> None:
    """A shift+click on the ground map at vehicle-frame (x, y): select the nearest frame, or
    choose the nearest route point for the current frame's pin / break (per
    ``state.click_mode``). A click never edits the alignment by itself: the chosen route
    point shows in the editor, and "Pin" / "Break here" (or P / B) applies it."""
    with state.lock:
        ctx = state.ctx
        if ctx is None:
            return
        pose = ctx.pose_xyzyaw[state.frame]
        xy_world = (T_world_vehicle(*pose) @ np.array([x_m, y_m, 0.0, 1.0]))[:2]
        if state.click_mode == "select frame":
            d = np.linalg.norm(ctx.pose_xyzyaw[:, :2] - xy_world, axis=1)
            state.set(frame=int(np.argmin(d)), playing=False)
            return
        k = int(np.argmin(np.linalg.norm(ctx.rp.xy_m - xy_world, axis=1)))
        what = "Break here" if state.click_mode.startswith("break") else "Pin"
        state.edit.message = f"route point {k} chosen for frame {state.frame}: press \"{what}\" to apply"
        state.set(selected_route_index=k)
