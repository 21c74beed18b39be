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
    al, rev = load_alignment(tiny_session)
    assert rev == 1 and (tiny_session / "alignment.json").is_file()
    again, rev2 = load_alignment(tiny_session)
    assert rev2 == 1
    np.testing.assert_array_equal(again.route_index, al.route_index)
    np.testing.assert_allclose(again.s_m, al.s_m, atol=1e-4)
    assert again.settings == al.settings


def test_conflicting_save_from_a_second_tab_is_refused(tiny_session: Path) -> None:
    al, rev = load_alignment(tiny_session)
    edited = align_session(Session.open(tiny_session), pins=(Pin(5, 3),))
    assert save_alignment(tiny_session, edited, expected_revision=rev) == 2  # tab A
    with pytest.raises(AlignmentConflict, match="revision is 2, expected 1"):
        save_alignment(tiny_session, al, expected_revision=rev)  # tab B still holds revision 1
    assert read_alignment(tiny_session)[0].pins == (Pin(5, 3),)


def test_history_and_undo(tiny_session: Path) -> None:
    session = Session.open(tiny_session)
    _, rev = load_alignment(tiny_session)
    rev = save_alignment(tiny_session, align_session(session, pins=(Pin(5, 3),)), rev)
    rev = save_alignment(tiny_session, align_session(session, pins=(Pin(5, 3), Pin(10, 6))), rev)
    assert alignment_history(tiny_session) == [1, 2, 3]
    rev = undo_alignment(tiny_session, rev)
    assert read_alignment(tiny_session)[0].pins == (Pin(5, 3),) and rev == 4
    rev = undo_alignment(tiny_session, rev)
    assert read_alignment(tiny_session)[0].pins == ()
    assert load_revision(tiny_session, 3).pins == (Pin(5, 3), Pin(10, 6))  # nothing is lost


def test_corrupt_file_is_a_clear_error_and_stays(tiny_session: Path) -> None:
    load_alignment(tiny_session)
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
    before, rev = load_alignment(tiny_session)
    text = (tiny_session / "alignment.json").read_bytes()
    proc = subprocess.run([sys.executable, "-c", CRASH, str(tiny_session)], capture_output=True)
    assert proc.returncode == 9, proc.stderr.decode()
    assert any(p.name.startswith("rev_000002.json.tmp") for p in (tiny_session / "alignment.history").iterdir())
    assert (tiny_session / "alignment.json").read_bytes() == text  # old file intact
    after, rev_after = load_alignment(tiny_session)
    assert rev_after == rev and after.pins == before.pins
    assert save_alignment(tiny_session, after, expected_revision=rev) == 2  # leftovers do not block saving
