"""Whole-drive export: the file rerun writes, read back with its own reader and its own verifier."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
from factories import require_tool

from navviz.cli import main
from navviz.log import streams as S
from navviz.log.export import export_session
from navviz.log.live import rerun_binary
from navviz.log.readback import STATIC, component_values, entity_tree, read_rrd, recording_properties
from navviz.log.stages import ExportConfig
from navviz.session import Session

SESSION_STREAMS = {
    S.WORLD, S.MAP_3D, S.TRAJECTORY, S.GPS_TRACK, S.VEHICLE, S.LASER, S.LASER_MOUNT, S.CAMERA, S.CAMERA_IMAGE,
    S.MAP_IMAGE, S.MAP_ROUTE, S.MAP_VEHICLE, S.GEO_GPS, S.GEO_VEHICLE, S.EVENTS,
}
PER_FRAME = (S.VEHICLE, S.CAMERA_IMAGE, S.LASER, S.MAP_VEHICLE, S.GEO_VEHICLE)


def test_export_sensors_reads_back(tmp_path: Path, tiny_session: Path) -> None:
    out = tmp_path / "tiny.rrd"
    res = export_session(tiny_session, out, ExportConfig(products=False))
    s = Session.open(tiny_session)
    assert res.frames == s.num_frames
    summary = read_rrd(out)
    assert summary.application_id == "navviz"
    assert summary.blueprints == 1
    assert SESSION_STREAMS <= summary.entities
    for ent in PER_FRAME:
        assert summary.rows[ent]["frame"] == s.num_frames, ent
        assert summary.rows[ent]["time"] == s.num_frames, ent
    assert summary.rows[S.TRAJECTORY] == {STATIC: 1}
    # laser points of frame 5, in the vehicle frame as stored
    (_, pts), = [tv for tv in component_values(out, S.LASER, "Points3D:positions") if tv[0] == 5]
    np.testing.assert_allclose(np.array(pts), s.laser(5).points_vehicle_m, atol=1e-6)
    assert "vehicle" in entity_tree(summary)
    props = recording_properties(out)
    assert props["navviz"]["rerun_sdk_version"] == ["0.41.0"]  # files load in this and the next version only
    assert props["export"]["frames"] == ["0:20"] and props["export"]["variant"] == ["none"]


def test_rerun_verify_accepts_the_export(tmp_path: Path, tiny_session: Path) -> None:
    exe = require_tool(str(rerun_binary()))
    out = tmp_path / "tiny.rrd"
    export_session(tiny_session, out, ExportConfig(frames=(3, 9)))
    proc = subprocess.run([exe, "rrd", "verify", str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    summary = read_rrd(out)
    assert summary.rows[S.VEHICLE]["frame"] == 6
    frames = [t for t, _ in component_values(out, S.VEHICLE, "Transform3D:translation")]
    assert frames == [3, 4, 5, 6, 7, 8]


def test_export_streams_to_the_file_while_logging(tmp_path: Path, tiny_session: Path) -> None:
    """The sink is set before the first log call: chunks reach the file during the export."""
    from navviz.log.export import log_drive
    from navviz.log.recording import close_recording, new_recording

    out = tmp_path / "stream.rrd"
    s = Session.open(tiny_session)
    sizes: list[int] = []
    rec = new_recording("t", rrd_path=out)

    def progress(done: int, total: int) -> None:
        if done % 5 == 0:
            rec.flush()
            sizes.append(out.stat().st_size)

    log_drive(rec, s, ExportConfig(products=False), progress=progress)
    close_recording(rec)
    jpeg_bytes = sum(len(s.image_jpeg(i)) for i in range(5))
    assert sizes[0] > jpeg_bytes  # the first 5 frames are already on disk
    assert sizes == sorted(sizes) and sizes[-1] > sizes[0]


def test_cli_export_and_errors(tmp_path: Path, tiny_session: Path, capsys) -> None:  # noqa: ANN001
    out = tmp_path / "cli.rrd"
    assert main(["export-rrd", str(tiny_session), "--out", str(out), "--frames", "0:4", "--sensors-only",
                 "--laser-stride", "2", "--summary"]) == 0
    printed = capsys.readouterr().out
    assert "wrote 4 frames" in printed and "camera" in printed
    (_, pts), = [tv for tv in component_values(out, S.LASER, "Points3D:positions") if tv[0] == 1]
    assert len(pts) == len(Session.open(tiny_session).laser(1).points_vehicle_m[::2])
    assert main(["export-rrd", str(tmp_path / "nope"), "--out", str(out)]) == 1
    assert main(["export-rrd", str(tiny_session)]) == 1  # neither --out nor --serve
    assert main(["export-rrd", str(tiny_session), "--out", str(out), "--frames", "50:60"]) == 1
    err = capsys.readouterr().err
    assert "nope" in err and "only 20 frames" in err
