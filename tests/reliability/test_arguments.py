"""Bad arguments and unwritable outputs, each run as a real process: one clear line and a
non-zero exit, never a traceback; read commands leave the session as they found it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from cli_runner import REPO, ForkServer

from navviz.session import layout as L

# (id, argv with {s} = session, {f} = a regular file used as a folder, {o} = a writable folder, message)
CASES = [
    ("instruction_xyz", ["instruction", "{s}", "--frame", "1", "--out", "{o}/a.xyz"], "unknown image kind"),
    ("instruction_nan_offset", ["instruction", "{s}", "--frame", "1", "--offset", "nan,0,0", "--out", "{o}/i.png"],
     "--offset"),
    ("instruction_frame_wild", ["instruction", "{s}", "--frame", "999", "--out", "{o}/i.png"], "outside"),
    ("instruction_unwritable", ["instruction", "{s}", "--frame", "1", "--out", "{f}/i.png"], "Not a directory"),
    ("costmap_nan_offset", ["costmap", "{s}", "--frame", "1", "--offset", "0,nan", "--out", "{o}/c.png"], "--offset"),
    ("costmap_unwritable", ["costmap", "{s}", "--frame", "1", "--real-path", "--plan", "none", "--out", "{f}/c.png"],
     "Not a directory"),
    ("export_unwritable", ["export-rrd", "{s}", "--frames", "0:1", "--sensors-only", "--out", "{f}/x.rrd"],
     "Not a directory"),
    ("export_nan_offset", ["export-rrd", "{s}", "--offset", "inf,0", "--out", "{o}/x.rrd"], "--offset"),
    ("simulate_unwritable", ["simulate", "--frames", "3", "--out", "{f}/sim"], "Not a directory"),
    ("align_spacing_tiny", ["align", "{s}", "--spacing", "1e-6"], "spacing_m must be within"),
    ("align_spacing_nan", ["align", "{s}", "--spacing", "nan"], "spacing_m must be within"),
    ("align_duplicate_pin", ["align", "{s}", "--pin", "5:3", "--pin", "5:9"], "pinned twice"),
    ("align_pin_break_same_frame", ["align", "{s}", "--pin", "5:3", "--break", "5:9"], "pinned twice"),
    ("evaluate_stride_zero", ["evaluate", "--sessions", "{s}", "--stride", "0"], "--stride"),
    ("evaluate_max_frames_zero", ["evaluate", "--sessions", "{s}", "--max-frames", "0"], "--max-frames"),
    ("validate_decode_negative", ["validate", "{s}", "--decode-every", "-1"], "--decode-every"),
    ("info_missing", ["info", "{o}/nope"], "not a session folder"),
]


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory: pytest.TempPathFactory, forkserver: ForkServer, base_session: Path) -> dict:
    root, base = tmp_path_factory.mktemp("args"), base_session
    (root / "file").write_text("a file, not a folder")
    jobs = []
    for name, argv, _ in CASES:
        s = root / name
        shutil.copytree(base, s)
        (root / f"{name}.out").mkdir()
        jobs.append((name, [a.format(s=s, f=root / "file", o=root / f"{name}.out") for a in argv]))
    return forkserver.run_all(jobs, cwd=root, timeout_s=120)


@pytest.mark.parametrize("name,argv,message", CASES, ids=[c[0] for c in CASES])
def test_bad_argument_is_one_clear_line(outcomes: dict, name: str, argv: list, message: str) -> None:
    r = outcomes[name]
    assert r.clean and r.rc in (1, 2), r.describe()
    last = r.stderr.strip().splitlines()[-1]
    assert message in last, r.describe()


def test_read_commands_never_write_into_the_session(forkserver: ForkServer, base_session: Path,
                                                   tmp_path: Path) -> None:
    s = shutil.copytree(base_session, tmp_path / "s")
    (s / L.ALIGNMENT).unlink()
    before = {p: p.stat().st_mtime_ns for p in s.rglob("*")}
    jobs = [("instruction", ["instruction", str(s), "--frame", "1", "--out", str(tmp_path / "i.png")]),
            ("costmap", ["costmap", str(s), "--frame", "1", "--out", str(tmp_path / "c.png")]),
            ("export", ["export-rrd", str(s), "--frames", "0:1", "--out", str(tmp_path / "x.rrd")])]
    res = forkserver.run_all(jobs, cwd=tmp_path, timeout_s=120)
    assert all(r.rc == 0 for r in res.values()), [r.describe() for r in res.values()]
    assert {p: p.stat().st_mtime_ns for p in s.rglob("*")} == before  # nothing written, nothing touched


def test_info_into_a_closed_pipe_prints_no_traceback(base_session: Path) -> None:
    s = base_session  # (info only reads)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = f"{sys.executable} -m navviz.cli info {s} | head -2"
    proc = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, env=env, timeout=300)
    assert len(proc.stdout.splitlines()) == 2
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr
