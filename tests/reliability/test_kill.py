"""kill -9 during ``export-rrd --out x.rrd``, ``simulate --overwrite`` and ``import kitti
--overwrite``: the output is always the old one intact or the new one complete, never lost or
cut short. Real processes, killed at measured points of their own progress (the hidden partial
file or staged folder appearing, growing, complete but not yet renamed) rather than after guessed
delays, so every kill lands where it can do harm and no run waits longer than it must.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest
from cli_runner import ForkServer
from factories import write_tiny_session
from kittifactory import write_kitti

from navviz.errors import NavvizError
from navviz.log.readback import has_footer, read_rrd
from navviz.session import Session, validate


def _kill_at(fs: ForkServer, argv: list[str], cwd: Path, glob: str, count: int = 1, min_bytes: int = 0) -> bool:
    """Run ``navviz ARGV`` and SIGKILL it as soon as ``count`` paths match ``glob`` under ``cwd``,
    the largest of at least ``min_bytes``; True if it was killed, False if it ended first."""
    o = fs.run(argv, cwd, kill_when={"glob": glob, "count": count, "min_bytes": min_bytes})
    assert not o.hung, o.describe()
    assert o.killed or o.rc == 0, o.describe()
    return o.killed


def _run(fs: ForkServer, argv: list[str], cwd: Path) -> None:
    o = fs.run(argv, cwd)
    assert o.rc == 0 and not o.hung, o.describe()


def _partials(folder: Path, name: str) -> list[Path]:
    return list(folder.glob(f".{name}.partial*"))


def _report(name: str, result: dict) -> None:
    print(json.dumps({name: {**result, "load_avg": os.getloadavg()}}))
    if os.environ.get("NAVVIZ_RELIABILITY_OUT"):
        p = Path(os.environ["NAVVIZ_RELIABILITY_OUT"]).with_name(f"kill_{name}.json")
        p.write_text(json.dumps(result, indent=1))


def _frames_in(rrd: Path) -> int:
    return read_rrd(rrd).rows["world/vehicle"]["frame"]


def test_kill_during_export_rrd_keeps_old_or_new(forkserver: ForkServer, base_session: Path, tmp_path: Path) -> None:
    out = tmp_path / "x.rrd"
    old = ["export-rrd", str(base_session), "--frames", "0:2", "--sensors-only", "--out", str(out)]
    # the new file: every frame, every laser point, so that writing it lasts long enough for the
    # 5 ms polls to catch each kill point (8 frames at stride 4 ended before 2 of 4 on an idle machine)
    new = ["export-rrd", str(base_session), "--frames", "0:20", "--laser-stride", "1", "--out", str(out)]
    _run(forkserver, new, tmp_path)  # the complete new file: the kill points are fractions of its size
    assert _frames_in(out) == 20
    new_size = out.stat().st_size
    _run(forkserver, old, tmp_path)
    assert _frames_in(out) == 2
    outcomes, killed_at = {"old": 0, "new": 0, "lost": 0}, []
    for frac in (0.0, 0.25, 0.5, 0.75):  # partial just created, a quarter, half, three quarters written
        n_bytes = max(1, int(frac * new_size))
        if _kill_at(forkserver, new, tmp_path, f".{out.name}.partial*", min_bytes=n_bytes):
            killed_at.append(n_bytes)
        try:
            assert has_footer(out)
            outcomes["old" if _frames_in(out) == 2 else "new"] += 1
        except (AssertionError, NavvizError, KeyError, FileNotFoundError):
            outcomes["lost"] += 1
        if out.exists() and has_footer(out) and _frames_in(out) == 20:
            _run(forkserver, old, tmp_path)  # the run ended before its kill point: the next starts from the old file
    _report("export_rrd", {"runs": 4, "killed": len(killed_at), "killed_at_bytes": killed_at,
                           "new_bytes": new_size, **outcomes})
    assert outcomes["lost"] == 0 and len(killed_at) >= 3, outcomes


def test_incomplete_rrd_is_refused_unless_salvaged(forkserver: ForkServer, base_session: Path, tmp_path: Path) -> None:
    out = tmp_path / "x.rrd"
    _run(forkserver, ["export-rrd", str(base_session), "--frames", "0:3", "--sensors-only", "--out", str(out)], tmp_path)
    data = out.read_bytes()
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(data[:-12])  # the last message whole, the footer gone: what a kill leaves
    with pytest.raises(NavvizError, match="incomplete .rrd"):
        read_rrd(cut)
    assert read_rrd(cut, salvage=True).rows["world/vehicle"]["frame"] == 3
    cut.write_bytes(data[: len(data) // 2])  # cut inside a message: salvage fails with one clear error
    with pytest.raises(NavvizError, match="cut.rrd"):
        read_rrd(cut, salvage=True)


def _old_or_new(out: Path, old_frames: int, new_frames: int, outcomes: dict) -> None:
    """Count what a killed or finished run left at ``out``: the old session whole (it alone has
    marker.txt), the new one complete and valid, or neither (lost)."""
    try:
        n = Session.open(out).num_frames
        if n == old_frames and (out / "marker.txt").exists():
            outcomes["old"] += 1
        elif n == new_frames and validate(out) == [] and not (out / "marker.txt").exists():
            outcomes["new"] += 1
        else:
            outcomes["lost"] += 1
    except NavvizError:
        outcomes["lost"] += 1


def _kill_series(fs: ForkServer, argv: list[str], cwd: Path, out: Path, points: dict[str, tuple[str, int]],
                 restore: Callable[[], None], old_frames: int, new_frames: int) -> dict:
    """Kill ``argv`` at each named point ``(glob under cwd, count)``, then run it to the end
    once; count what each run left at ``out``."""
    outcomes, killed = {"old": 0, "new": 0, "lost": 0}, []
    for name, (glob, count) in points.items():
        if _kill_at(fs, argv, cwd, glob, count):
            killed.append(name)
        _old_or_new(out, old_frames, new_frames, outcomes)
        if not (out / "marker.txt").exists():
            restore()  # the run ended before its kill point: the next one starts from the old session
    _run(fs, argv, cwd)  # the uninterrupted run publishes the new session
    _old_or_new(out, old_frames, new_frames, outcomes)
    return {"runs": len(points) + 1, "killed": killed, **outcomes}


def _staged_points(name: str, frames: int) -> dict[str, tuple[str, int]]:
    """Where to kill a command that stages a session in ``.NAME.partial<pid>``: its first frame,
    half its frames, its manifest (written last, just before the swap)."""
    return {"first frame staged": (f".{name}.partial*/camera/*.jpg", 1),
            "half the frames staged": (f".{name}.partial*/camera/*.jpg", frames // 2),
            "manifest staged (just before the swap)": (f".{name}.partial*/manifest.json", 1)}


def test_kill_during_simulate_overwrite_keeps_old_or_new(forkserver: ForkServer, tmp_path: Path) -> None:
    out = tmp_path / "sim"

    def args(frames: int, dest: Path) -> list[str]:
        return ["simulate", "--route", "demo", "--image-hw", "48", "64", "--frames", str(frames), "--out", str(dest)]

    _run(forkserver, args(6, tmp_path / "old"), tmp_path)
    restore = lambda: _put_old(out, tmp_path / "old")  # noqa: E731
    restore()
    result = _kill_series(forkserver, [*args(12, out), "--overwrite"], tmp_path, out, _staged_points(out.name, 12),
                          restore, 6, 12)
    _report("simulate_overwrite", result)
    assert result["lost"] == 0 and len(result["killed"]) >= 2 and result["new"] >= 1, result
    assert not _partials(tmp_path, out.name) or result["killed"]  # a staged folder only from killed runs


def test_kill_during_import_overwrite_keeps_old_or_new(forkserver: ForkServer, tmp_path: Path) -> None:
    """The importers publish through ``navviz.io.output.staged_folder`` (one rename or exchange)."""
    write_tiny_session(tmp_path / "src", frames=12)
    drive, velo_h = write_kitti(tmp_path / "src", tmp_path / "kitti")
    write_tiny_session(tmp_path / "small", frames=5)
    out = tmp_path / "imp"
    restore = lambda: _put_old(out, tmp_path / "small")  # noqa: E731
    restore()
    argv = ["import", "kitti", str(drive), "--velodyne-height", str(velo_h), "--out", str(out), "--overwrite"]
    result = _kill_series(forkserver, argv, tmp_path, out, _staged_points(out.name, 12), restore, 5, 12)
    _report("import_overwrite", result)
    assert result["lost"] == 0 and len(result["killed"]) >= 2 and result["new"] >= 1, result


def _put_old(out: Path, old: Path) -> None:
    """Make ``out`` the recognisable old session: a copy of ``old`` with a hand-made marker."""
    shutil.rmtree(out, ignore_errors=True)
    shutil.copytree(old, out)
    (out / "marker.txt").write_text("the old session")
