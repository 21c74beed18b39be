"""The alignment file: revisions, conflicts, history and undo, corrupt files, crashes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from navviz.errors import SessionError
from navviz.route.align import Pin, align_session
from navviz.route.store import (
    HISTORY_KEEP,
    AlignmentConflict,
    alignment_history,
    load_alignment,
    load_revision,
    read_alignment,
    save_alignment,
    undo_alignment,
)
from navviz.session import Session


def test_load_computes_saves_and_round_trips(tiny_session: Path) -> None:
    assert read_alignment(tiny_session) is None
    computed, rev0 = load_alignment(tiny_session)  # a read: computed, not written
    assert rev0 == 0 and not (tiny_session / "alignment.json").exists()
    al, rev = load_alignment(tiny_session, save=True)
    assert rev == 1 and (tiny_session / "alignment.json").is_file()
    np.testing.assert_array_equal(computed.route_index, al.route_index)
    again, rev2 = load_alignment(tiny_session)
    assert rev2 == 1
    np.testing.assert_array_equal(again.route_index, al.route_index)
    np.testing.assert_allclose(again.s_m, al.s_m, atol=1e-4)
    assert again.settings == al.settings


def test_conflicting_save_from_a_second_tab_is_refused(tiny_session: Path) -> None:
    al, rev = load_alignment(tiny_session, save=True)
    edited = align_session(Session.open(tiny_session), pins=(Pin(5, 3),))
    assert save_alignment(tiny_session, edited, expected_revision=rev) == 2  # tab A
    with pytest.raises(AlignmentConflict, match="revision is 2, expected 1"):
        save_alignment(tiny_session, al, expected_revision=rev)  # tab B still holds revision 1
    assert read_alignment(tiny_session)[0].pins == (Pin(5, 3),)


def test_history_and_undo(tiny_session: Path) -> None:
    session = Session.open(tiny_session)
    _, rev = load_alignment(tiny_session, save=True)
    rev = save_alignment(tiny_session, align_session(session, pins=(Pin(5, 3),)), rev)
    rev = save_alignment(tiny_session, align_session(session, pins=(Pin(5, 3), Pin(10, 6))), rev)
    assert alignment_history(tiny_session) == [1, 2, 3]
    rev = undo_alignment(tiny_session, rev)
    assert read_alignment(tiny_session)[0].pins == (Pin(5, 3),) and rev == 4
    rev = undo_alignment(tiny_session, rev)
    assert read_alignment(tiny_session)[0].pins == ()
    assert load_revision(tiny_session, 3).pins == (Pin(5, 3), Pin(10, 6))  # nothing is lost


def test_corrupt_file_is_a_clear_error_and_stays(tiny_session: Path) -> None:
    load_alignment(tiny_session, save=True)
    path = tiny_session / "alignment.json"
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    with pytest.raises(SessionError, match="alignment.json: corrupt alignment file"):
        load_alignment(tiny_session)
    assert path.read_text() == text[: len(text) // 2]  # the read did not touch it
    doc = json.loads(text)
    doc["result"]["s_m"] = doc["result"]["s_m"][:-1]
    path.write_text(json.dumps(doc))
    with pytest.raises(SessionError, match="entries for 20 frames"):
        load_alignment(tiny_session)


CRASH = """
import os, sys
from navviz.route.align import Pin, align_session
from navviz.route.store import load_alignment, save_alignment
from navviz.session import Session
folder = sys.argv[1]
al = align_session(Session.open(folder), pins=(Pin(5, 3),))
def power_cut(fd):
    os._exit(9)  # the process dies after writing the temporary file, before the rename
os.fsync = power_cut
save_alignment(folder, al, expected_revision=1)
"""


def test_save_survives_a_crash_mid_write(tiny_session: Path) -> None:
    before, rev = load_alignment(tiny_session, save=True)
    text = (tiny_session / "alignment.json").read_bytes()
    proc = subprocess.run([sys.executable, "-c", CRASH, str(tiny_session)], capture_output=True)
    assert proc.returncode == 9, proc.stderr.decode()
    assert any(p.name.startswith("rev_000002.json.tmp") for p in (tiny_session / "alignment.history").iterdir())
    assert (tiny_session / "alignment.json").read_bytes() == text  # old file intact
    after, rev_after = load_alignment(tiny_session)
    assert rev_after == rev and after.pins == before.pins
    assert save_alignment(tiny_session, after, expected_revision=rev) == 2  # leftovers do not block saving
    leftovers = [p for d in (tiny_session, tiny_session / "alignment.history") for p in d.glob("*.tmp*")]
    assert leftovers == []  # the killed save's temporary file (its process is gone) was cleaned up


def test_history_is_pruned_but_kept_revisions_stay(tiny_session: Path) -> None:
    """Policy: the newest HISTORY_KEEP revisions, revision 1 and every keep=True revision."""
    from navviz.route.store import kept_revisions

    session = Session.open(tiny_session)
    al, rev = load_alignment(tiny_session, save=True)
    pinned = align_session(session, pins=(Pin(5, 3),))
    for k in range(HISTORY_KEEP + 20):
        rev = save_alignment(tiny_session, pinned if k % 2 else al, rev, keep=(k == 7))
    hist = alignment_history(tiny_session)
    assert rev == HISTORY_KEEP + 21
    assert hist == [1, 9] + list(range(rev - HISTORY_KEEP + 1, rev + 1))  # rev 9 = the keep=True save
    assert kept_revisions(tiny_session) == {9}
    assert load_revision(tiny_session, 9).pins == (Pin(5, 3),)  # k == 7 (odd) saved `pinned`
    assert undo_alignment(tiny_session, rev) == rev + 1  # the previous revision is still there


def test_a_read_writes_nothing_and_a_failed_save_is_one_error(tiny_session: Path) -> None:
    listing = {p: p.stat().st_mtime_ns for p in tiny_session.rglob("*")}
    al, rev = load_alignment(tiny_session)  # what instruction / costmap / export-rrd call
    assert rev == 0 and al.num_frames == 20
    assert {p: p.stat().st_mtime_ns for p in tiny_session.rglob("*")} == listing
    (tiny_session / "alignment.history").write_text("a file where the history folder goes")
    with pytest.raises(SessionError, match="cannot save the alignment"):  # works as root too
        save_alignment(tiny_session, al, expected_revision=0)
    assert not (tiny_session / "alignment.json").exists()
