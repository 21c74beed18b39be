"""kill -9 during ``export-rrd --out x.rrd`` and ``simulate --overwrite``: the output is always
the old one intact or the new one complete, never lost or cut short. Real processes, killed
at moments spread over a measured uninterrupted run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from corruptions import make_base

from navviz.errors import NavvizError
from navviz.log.readback import has_footer, read_rrd
from navviz.session import Session, validate

REPO = Path(__file__).resolve().parents[2]
KILLS = 5
ENV = {**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1", "TQDM_DISABLE": "1"}


def _navviz(*argv: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "navviz.cli", *argv], env=ENV, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)


def _run_killed(argv: list[str], after_s: float) -> bool:
    """Start ``navviz ARGV``, SIGKILL it ``after_s`` seconds later; True if it was killed (not done)."""
    proc = _navviz(*argv)
    try:
        proc.wait(timeout=after_s)
        return False
    except subprocess.TimeoutExpired:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        return True


def _timed(argv: list[str]) -> float:
    t0 = time.monotonic()
    proc = _navviz(*argv)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err.decode()[-2000:]
    return time.monotonic() - t0


def _frames_in(rrd: Path) -> int:
    return read_rrd(rrd).rows["world/vehicle"]["frame"]


def _report(name: str, result: dict) -> None:
    print(json.dumps({name: result}))
    if os.environ.get("NAVVIZ_RELIABILITY_OUT"):
        p = Path(os.environ["NAVVIZ_RELIABILITY_OUT"]).with_name(f"kill_{name}.json")
        p.write_text(json.dumps(result, indent=1))


def test_kill_during_export_rrd_keeps_old_or_new(tmp_path: Path) -> None:
    session = make_base(tmp_path / "s")
    out = tmp_path / "x.rrd"
    old = ["export-rrd", str(session), "--frames", "0:2", "--sensors-only", "--out", str(out)]
    new = ["export-rrd", str(session), "--frames", "0:8", "--laser-stride", "4", "--out", str(out)]
    _timed(old)
    assert _frames_in(out) == 2
    full_s = _timed(new)  # measure the run the kills interrupt
    assert _frames_in(out) == 8
    _timed(old)
    kills, outcomes = 0, {"old": 0, "new": 0, "lost": 0}
    for k in range(KILLS):
        kills += _run_killed(new, full_s * (0.2 + 0.75 * k / (KILLS - 1)))
        try:
            assert has_footer(out)
            outcomes["old" if _frames_in(out) == 2 else "new"] += 1
        except (AssertionError, NavvizError, KeyError, FileNotFoundError):
            outcomes["lost"] += 1
        if _frames_in(out) == 8:
            _timed(old)  # start the next kill from the old file again
    _report("export_rrd", {"runs": KILLS, "killed": kills, **outcomes})
    assert outcomes["lost"] == 0 and kills >= KILLS - 2, outcomes
    assert not list(tmp_path.glob(".x.rrd.partial*")) or kills  # partials only from killed runs


def test_incomplete_rrd_is_refused_unless_salvaged(tmp_path: Path) -> None:
    session = make_base(tmp_path / "s")
    out = tmp_path / "x.rrd"
    _timed(["export-rrd", str(session), "--frames", "0:3", "--sensors-only", "--out", str(out)])
    data = out.read_bytes()
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(data[:-12])  # the last message whole, the footer gone: what a kill leaves
    with pytest.raises(NavvizError, match="incomplete .rrd"):
        read_rrd(cut)
    assert read_rrd(cut, salvage=True).rows["world/vehicle"]["frame"] == 3
    cut.write_bytes(data[: len(data) // 2])  # cut inside a message: salvage fails with one clear error
    with pytest.raises(NavvizError, match="cut.rrd"):
        read_rrd(cut, salvage=True)


@pytest.mark.slow
def test_kill_during_simulate_overwrite_keeps_old_or_new(tmp_path: Path) -> None:
    out = tmp_path / "sim"
    args = ["simulate", "--route", "demo", "--image-hw", "48", "64", "--out", str(out)]
    _timed([*args, "--frames", "6"])
    (out / "marker.txt").write_text("the old session")  # only the old session has it
    full_s = _timed([*args, "--frames", "12", "--overwrite"])
    assert Session.open(out).num_frames == 12
    outcomes, kills = {"old": 0, "new": 0, "lost": 0}, 0
    for frac in (0.5, 0.8, 0.95):
        _timed([*args, "--frames", "6", "--overwrite"])
        (out / "marker.txt").write_text("the old session")
        kills += _run_killed([*args, "--frames", "12", "--overwrite"], full_s * frac)
        try:
            n = Session.open(out).num_frames
            if n == 6 and (out / "marker.txt").exists():
                outcomes["old"] += 1
            elif n == 12 and validate(out) == []:
                outcomes["new"] += 1
            else:
                outcomes["lost"] += 1
        except NavvizError:
            outcomes["lost"] += 1
    _report("simulate_overwrite", {"runs": 3, "killed": kills, **outcomes})
    assert outcomes["lost"] == 0 and kills >= 2, outcomes
