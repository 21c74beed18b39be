"""The live viewer: the bundled rerun server + web viewer on 127.0.0.1 with a capped replay buffer."""

from __future__ import annotations

import subprocess
import time
import urllib.request
from pathlib import Path

import psutil
import pytest
from factories import require_tool

from navviz.log import streams as S
from navviz.log.export import export_session, log_drive
from navviz.log.live import LiveViewer, free_port, rerun_binary
from navviz.log.readback import component_values, read_rrd
from navviz.log.recording import close_recording, new_recording
from navviz.log.stages import ExportConfig
from navviz.session import Session


def _late_client_rows(viewer: LiveViewer, tmp_path: Path, want_static: str, timeout_s: float = 30.0) -> dict:
    """Connect a second rerun process after the export (a late viewer) and save what the
    server replays to it (to ``tmp_path/replayed.rrd``); returns rows per entity once
    ``want_static`` and then no new rows have arrived."""
    out = tmp_path / "replayed.rrd"
    cmd = [str(rerun_binary()), "--bind", "127.0.0.1", "--port", str(free_port()), "--connect", viewer.grpc_url,
           "--save", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + timeout_s
        rows: dict = {}
        while time.monotonic() < deadline:
            time.sleep(0.5)
            if out.is_file() and out.stat().st_size > 0:
                try:
                    rows = read_rrd(out, salvage=True).rows  # still being written: no footer yet
                except Exception:  # noqa: BLE001 - the file is still being written
                    continue
                if want_static in rows:
                    time.sleep(1.5)
                    again = read_rrd(out, salvage=True).rows
                    if again == rows:
                        return rows
        return rows
    finally:
        proc.terminate()
        proc.wait(timeout=10)


@pytest.mark.filterwarnings("ignore::Warning")
def test_live_server_binds_localhost_and_replays(tmp_path: Path, tiny_session: Path) -> None:
    require_tool(str(rerun_binary()))
    with LiveViewer.start() as viewer:
        listening = {c.laddr.ip for c in psutil.Process(viewer.process.pid).net_connections("inet")
                     if c.status == psutil.CONN_LISTEN}
        assert listening == {"127.0.0.1"}
        with urllib.request.urlopen(f"http://127.0.0.1:{viewer.web_port}/", timeout=10) as resp:
            assert resp.status == 200 and b"<html" in resp.read().lower()
        res = export_session(tiny_session, None, ExportConfig(products=False), grpc_url=viewer.grpc_url)
        assert res.path is None and res.frames == 20
        rows = _late_client_rows(viewer, tmp_path, S.TRAJECTORY)
    assert rows[S.VEHICLE]["frame"] == 20
    assert rows[S.CAMERA_IMAGE]["frame"] == 20


@pytest.mark.filterwarnings("ignore::Warning")
def test_live_replay_buffer_is_capped(tmp_path: Path, tiny_session: Path) -> None:
    """Past the memory limit the server drops the oldest frames; static data stays."""
    require_tool(str(rerun_binary()))
    with LiveViewer.start(server_memory_limit="150KiB") as viewer:
        rec = new_recording("capped", grpc_url=viewer.grpc_url)
        # flush every frame so each frame is its own chunk (the server drops whole chunks)
        log_drive(rec, Session.open(tiny_session), ExportConfig(products=False, map_in_3d=False),
                  progress=lambda done, total: rec.flush())
        close_recording(rec)
        rows = _late_client_rows(viewer, tmp_path, S.TRAJECTORY)
    assert S.TRAJECTORY in rows  # static: never dropped
    kept = [t for t, _ in component_values(tmp_path / "replayed.rrd", S.CAMERA_IMAGE, "EncodedImage:blob", salvage=True)]
    assert 0 < len(kept) < 20
    assert kept[-1] == 19 and kept[0] > 0  # the oldest frames went, the newest stayed


def test_cli_serve(tiny_session: Path, capsys) -> None:  # noqa: ANN001
    from navviz.cli import main

    require_tool(str(rerun_binary()))
    assert main(["export-rrd", str(tiny_session), "--serve", "--serve-for", "0.5", "--sensors-only",
                 "--server-memory-limit", "64MiB"]) == 0
    out = capsys.readouterr().out
    assert "live viewer: http://127.0.0.1:" in out and "replay buffer 64MiB" in out and "wrote 20 frames" in out
