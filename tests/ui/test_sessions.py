"""Only folders inside the sessions root can be opened; the dropdown's summaries."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from factories import write_tiny_session

from navviz.ui.sessions import SessionPathError, list_sessions, resolve_session


def test_names_outside_the_root_are_refused(tmp_path: Path) -> None:
    root = tmp_path / "sessions"
    root.mkdir()
    outside = write_tiny_session(tmp_path / "secret", frames=3)
    os.symlink(outside, root / "link_out")
    for bad in ("..", ".", "", "../secret", "/etc", "a/b", "link_out"):
        with pytest.raises(SessionPathError):
            resolve_session(root, bad)


def test_list_sessions_summaries(tmp_path: Path) -> None:
    root = tmp_path / "sessions"
    write_tiny_session(root / "drive", frames=20)
    (root / "empty").mkdir()
    (root / "broken").mkdir()
    (root / "broken" / "manifest.json").write_text("{")
    infos = {i.name: i for i in list_sessions(root)}
    assert set(infos) == {"drive", "broken"}  # folders without a manifest are not sessions
    d = infos["drive"]
    assert d.frames == 20 and d.problem is None
    assert d.km == pytest.approx(0.5 * 19 / 1000, rel=1e-6)  # 0.5 m per frame along x
    assert "20 frames" in d.label and "simulator" in d.label
    assert infos["broken"].problem and "broken" in infos["broken"].label
    assert resolve_session(root, "drive") == (root / "drive").resolve()
