"""The web tool's record toggle: frames and user actions from several threads into one .rrd."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np

from navviz.log import streams as S
from navviz.log.readback import component_values, read_rrd
from navviz.log.recorder import RECORDINGS_DIR, SessionRecorder
from navviz.log.recording import LoggedFrame
from navviz.session import Session


def test_events_land_at_the_frame_shown(tiny_session: Path) -> None:
    s = Session.open(tiny_session)
    recorder = SessionRecorder.start(s)
    assert recorder.path is not None and recorder.path.parent == tiny_session / RECORDINGS_DIR
    recorder.frame(3, LoggedFrame(metrics={"iou": 0.5}))

    def callback() -> None:  # a viser callback on another thread: no rerun time set there
        recorder.event("instruction_injected", fake="left")

    t = threading.Thread(target=callback)
    t.start()
    t.join()
    recorder.frame(8)
    recorder.event("pin_added", frame=5, route_index=12)
    path = recorder.close()
    assert recorder.close() == path  # idempotent
    recorder.event("ignored_after_close")

    events = component_values(path, S.EVENTS, "TextLog:text")
    assert [(f, v[0]) for f, v in events] == [
        (0, "recording_started session=tiny"),
        (3, "instruction_injected fake=left"),
        (5, "pin_added route_index=12"),
        (8, "recording_stopped"),
    ]
    summary = read_rrd(path)
    assert summary.rows[S.VEHICLE]["frame"] == 2
    assert "log_time" in summary.rows[S.VEHICLE]  # a UI recording keeps wall-clock time
    assert summary.blueprints == 1


def test_parallel_frames_are_all_recorded(tiny_session: Path, tmp_path: Path) -> None:
    s = Session.open(tiny_session)
    recorder = SessionRecorder.start(s, tmp_path / "ui.rrd")
    threads = [threading.Thread(target=recorder.frame, args=(i,)) for i in range(12)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    recorder.close()
    frames = [f for f, _ in component_values(tmp_path / "ui.rrd", S.VEHICLE, "Transform3D:translation")]
    assert sorted(frames) == list(range(12))
    want = s.pose_at_frames(np.array([7]))[0, :3]
    (_, t7), = [tv for tv in component_values(tmp_path / "ui.rrd", S.VEHICLE, "Transform3D:translation")
                if tv[0] == 7]
    np.testing.assert_allclose(t7[0], want, atol=1e-5)


def test_recorder_adds_the_cost_map_mesh(tiny_session: Path, tmp_path: Path) -> None:
    from navviz.costmap import build_cost_map

    s = Session.open(tiny_session)
    prob = np.zeros((64, 96), np.float32)
    prob[40:, 30:66] = 1.0
    cm = build_cost_map(prob, s.laser(2), s.manifest.calibration)
    recorder = SessionRecorder.start(s, tmp_path / "cm.rrd")
    recorder.frame(2, LoggedFrame(path_prob=prob, cost_map=cm))
    recorder.close()
    summary = read_rrd(tmp_path / "cm.rrd")
    assert summary.rows[S.COST_MESH]["frame"] == 1 and summary.rows[S.COST_IMAGE]["frame"] == 1
