"""The web tool as a service manager runs it: SIGTERM stops it cleanly, live viewer included."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from factories import write_tiny_session
from uihelpers import free_port

ROOT = Path(__file__).resolve().parents[2]


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie (exited, not yet reaped by its parent) is gone for our purpose
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


def test_sigterm_stops_the_app_and_its_live_rerun_viewer(tmp_path: Path) -> None:
    """Issue 21, 11: SIGTERM left the app's Rerun viewer running and holding its ports."""
    write_tiny_session(tmp_path / "drive", frames=5)
    script = textwrap.dedent(f"""
        import sys
        from navviz.ui import app as A
        build = A.build_app
        def build_and_start_viewer(*a, **k):  # as a page's "Open live viewer" does
            app = build(*a, **k)
            print("VIEWER", app.live.get().process.pid, flush=True)
            return app
        A.build_app = build_and_start_viewer
        sys.exit(A.main(["--sessions", {str(tmp_path)!r}, "--port", "{free_port()}"]))
    """)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            env=env, text=True)
    viewer_pid, lines = None, []
    t0 = time.time()
    while viewer_pid is None or not any("serving" in x for x in lines):
        line = proc.stdout.readline()
        assert line or proc.poll() is None, "".join(lines)
        lines.append(line)
        if line.startswith("VIEWER"):
            viewer_pid = int(line.split()[1])
        assert time.time() - t0 < 120, "".join(lines)
    assert alive(viewer_pid)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 0, proc.stdout.read()
    t0 = time.time()
    while alive(viewer_pid) and time.time() - t0 < 10:
        time.sleep(0.1)
    assert not alive(viewer_pid), "the live viewer outlived the app"
