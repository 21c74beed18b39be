"""The alignment editor's actions on a real session and the route stage's store."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from factories import write_tiny_session

from navviz.route import Pin, read_alignment
from navviz.session import Session
from navviz.ui import editor
from navviz.ui.pipeline import DriveContext
from navviz.ui.state import AppState


def open_state(root: Path) -> AppState:
    ctx = DriveContext.open(Session.open(root / "drive"))
    st = AppState(root, session_name="drive", ctx=ctx)
    st.edit = editor.fresh_edit(ctx)
    return st


def test_pin_moves_frames_undo_redo(tmp_path: Path) -> None:
    write_tiny_session(tmp_path / "drive", frames=40)
    st = open_state(tmp_path)
    before = st.ctx.alignment
    target = int(before.route_index[20]) + 3
    editor.pin(st, 20, target)
    after = st.ctx.alignment
    assert Pin(20, target, "pin") in after.pins
    assert after.route_index[20] == target
    changed = np.flatnonzero(before.route_index != after.route_index)
    assert set(changed) <= set(st.edit.moved_frames) and 20 in st.edit.moved_frames
    k = int(np.flatnonzero(st.edit.moved_frames == 20)[0])
    assert st.edit.moved_m[k] == abs(after.s_m[20] - before.s_m[20]) > 0
    editor.undo(st)
    assert np.array_equal(st.ctx.alignment.route_index, before.route_index) and not st.ctx.alignment.pins
    editor.redo(st)
    assert np.array_equal(st.ctx.alignment.route_index, after.route_index)
    editor.remove_pin(st, 20)
    assert not st.ctx.alignment.pins


def test_save_writes_the_store_and_a_stale_tab_gets_a_conflict(tmp_path: Path) -> None:
    write_tiny_session(tmp_path / "drive", frames=40)
    a, b = open_state(tmp_path), open_state(tmp_path)
    assert a.ctx.revision == b.ctx.revision
    editor.pin(a, 10, int(a.ctx.alignment.route_index[10]) + 2)
    ok, _ = editor.save(a)
    assert ok
    saved, rev = read_alignment(tmp_path / "drive")
    assert rev == a.ctx.revision and tuple(saved.pins) == tuple(a.ctx.alignment.pins)
    editor.pin(b, 30, int(b.ctx.alignment.route_index[30]) + 1)
    ok, why = editor.save(b)
    assert not ok and "conflict" in b.edit.message.lower()
    saved2, rev2 = read_alignment(tmp_path / "drive")
    assert rev2 == rev and tuple(saved2.pins) == tuple(saved.pins), "the first save was not overwritten"
    editor.reload(b)
    assert tuple(b.ctx.alignment.pins) == tuple(saved.pins) and b.ctx.revision == rev


def test_undoing_back_to_the_saved_pins_leaves_nothing_unsaved(tmp_path: Path) -> None:
    """Issue 21 (low): "unsaved edits" stayed after undoing back to the saved revision."""
    write_tiny_session(tmp_path / "drive", frames=40)
    st = open_state(tmp_path)
    editor.pin(st, 10, int(st.ctx.alignment.route_index[10]) + 2)
    assert st.edit.dirty
    editor.undo(st)
    assert not st.edit.dirty
    editor.redo(st)
    assert st.edit.dirty
    assert editor.save(st)[0] and not st.edit.dirty
    editor.pin(st, 20, int(st.ctx.alignment.route_index[20]) + 1)
    editor.undo(st)
    assert not st.edit.dirty, "back at the pins just saved"
    editor.undo(st)
    assert st.edit.dirty, "before the save: not what is on disk"


def test_an_edit_shows_its_alignment_before_its_pins_and_a_save_its_revision_before_clean(
        tmp_path: Path) -> None:
    """Other threads (the page's handlers, the tests) read the state without its lock: the
    moment the edit shows new pins, the context must already hold the alignment solved from
    them; the moment the edits read as saved, it must carry the saved revision. The suite's
    browser test saw "clean" with the old revision once on CI."""
    from dataclasses import dataclass

    from navviz.ui.state import EditState

    write_tiny_session(tmp_path / "drive", frames=40)
    st = open_state(tmp_path)
    cleaned_at: list[int] = []
    pins_then: list[tuple[tuple, tuple]] = []

    @dataclass
    class Watched(EditState):
        def __setattr__(self, name: str, value: object) -> None:
            if name == "dirty" and value is False and self.__dict__.get("dirty", False):
                cleaned_at.append(st.ctx.revision)
            if name == "pins" and "pins" in self.__dict__:
                pins_then.append((tuple(value), tuple(st.ctx.alignment.pins)))  # type: ignore[arg-type]
            super().__setattr__(name, value)

    st.edit = Watched(**vars(editor.fresh_edit(st.ctx)))
    editor.pin(st, 10, int(st.ctx.alignment.route_index[10]) + 2)
    editor.pin(st, 30, int(st.ctx.alignment.route_index[30]) + 1)
    editor.undo(st)
    assert st.edit.dirty and len(pins_then) == 3
    for shown, held in pins_then:
        assert shown == held, "the edit showed pins the context's alignment did not hold yet"
    assert editor.save(st)[0]
    _, rev = read_alignment(tmp_path / "drive")
    assert cleaned_at == [rev], "edits read as saved while the context still had the old revision"
