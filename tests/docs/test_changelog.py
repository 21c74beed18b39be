"""CHANGELOG.md's generator groups commits by working session and by area, newest first."""

from __future__ import annotations

from datetime import datetime

from tools.changelog import GAP_MIN, render


def _at(hh_mm: str) -> datetime:
    return datetime.strptime(f"2026-12-12 {hh_mm}", "%Y-%m-%d %H:%M")


def test_sessions_areas_and_merges() -> None:
    later = 20 + GAP_MIN + 1  # minutes after 10:00: more than GAP_MIN after the 10:20 commit
    gap_later = f"{10 + later // 60:02d}:{later % 60:02d}"
    commits = [(_at("10:00"), "a1", "ui: first"), (_at("10:10"), "a2", "ui: second"),
               (_at("10:20"), "a3", "README: words"), (_at(gap_later), "b1", "merge i16 (importers) into main")]
    text = render(commits)
    new, old = text.index("(1 commits)"), text.index("(3 commits)")
    assert new < old  # newest session first
    assert "**merged**\n\n- merge i16 (importers) into main (b1)" in text
    ui = text[text.index("**ui**"):]
    assert ui.index("- second (a2)") < ui.index("- first (a1)")  # newest first within an area
    assert "10:00-10:20" in text
