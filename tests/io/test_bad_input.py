"""Bad input to the importers: one line naming the file and the topic / frame, exit 1, no
traceback, and nothing left at --out (nor the temporary folder beside it)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from bagfactory import BagSpec, write_bag

from navviz.cli import main
from navviz.session import Session, SessionWriter

ROOT = Path(__file__).parents[2]


def _run(capsys, tmp_path: Path, argv: list[str]) -> str:
    out = tmp_path / "sessions" / "imp"
    code = main(["import", *argv, "--out", str(out)])
    err = capsys.readouterr().err.replace("\r", "\n")
    assert code == 1, err
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("importing:")]  # the progress bar
    assert len(lines) == 1 and "Traceback" not in err, err
    err = lines[0]
    assert not out.exists() and not list(out.parent.glob(".imp.*")) if out.parent.exists() else True
    return err


def _origin(sim: Path) -> list[str]:
    lat, lon = Session.open(sim).manifest.georef.origin_lat_lon
    return ["--origin", f"{lat},{lon}"]


@pytest.mark.parametrize("spoil,fmt,words", [
    ("no_camera", "ros1", ["no camera topic"]),
    ("two_cameras", "ros2-sqlite3", ["/camera/image/compressed, /camera2/image/compressed", "--topic camera="]),
    ("no_xyz", "ros2-mcap", ["/velodyne_points", "no field x, y, z"]),
    ("no_tf_static", "ros1", ["/velodyne_points", "'velodyne'", "tf_static"]),
    ("unsorted", "ros1", ["/velodyne_points", "go back in time"]),
    ("nan_fix", "mcap", ["/gps/fix", "message 2", "nan"]),
    ("pose_gap", "ros2-sqlite3", ["/odom", "gap in the precise poses"]),
])
def test_spoiled_bags(sim_drive, tmp_path, capsys, spoil, fmt, words):
    bag = write_bag(sim_drive, tmp_path / "bag", BagSpec(fmt=fmt, spoil=spoil))
    err = _run(capsys, tmp_path, ["rosbag", str(bag), *_origin(sim_drive)])
    assert str(bag) in err
    for w in words:
        assert w in err, err


def test_no_origin_and_no_rtk_names_what_is_missing(sim_drive, tmp_path, capsys):
    bag = write_bag(sim_drive, tmp_path / "bag", BagSpec(fmt="ros1"))
    err = _run(capsys, tmp_path, ["rosbag", str(bag)])
    assert "--origin" in err and "--topic rtk=" in err


def test_unknown_topic_and_role(sim_drive, tmp_path, capsys):
    bag = write_bag(sim_drive, tmp_path / "bag", BagSpec(fmt="ros1"))
    assert "/nope: no such topic" in _run(capsys, tmp_path, ["rosbag", str(bag), "--topic", "camera=/nope",
                                                             *_origin(sim_drive)])
    assert "is sensor_msgs/msg/NavSatFix, the laser role needs" in _run(
        capsys, tmp_path, ["rosbag", str(bag), "--topic", "laser=/gps/fix", *_origin(sim_drive)])


@pytest.mark.parametrize("fmt", ["ros1", "mcap", "ros2-sqlite3"])
def test_truncated_or_corrupt_bags(sim_drive, tmp_path, capsys, fmt):
    bag = write_bag(sim_drive, tmp_path / "bag", BagSpec(fmt=fmt))
    f = bag if bag.is_file() else next(bag.glob("*.db3"))
    data = f.read_bytes()
    if fmt == "ros2-sqlite3":
        f.write_bytes(data[:100] + b"\x00" * 4096 + data[4196:])  # the sqlite pages are overwritten
    else:
        f.write_bytes(data[: len(data) // 2])  # truncated half way
    err = _run(capsys, tmp_path, ["rosbag", str(bag), *_origin(sim_drive)])
    assert str(bag) in err and ("corrupt" in err or "truncated" in err), err


def test_missing_path(tmp_path, capsys):
    assert "no such bag" in _run(capsys, tmp_path, ["rosbag", str(tmp_path / "missing.bag")])
    assert "not a folder" in _run(capsys, tmp_path, ["kitti", str(tmp_path / "missing_sync")])


def test_interrupted_import_leaves_nothing(sim_drive, tmp_path, monkeypatch):
    """Ctrl-C in the middle of the frames: exit 130, no session and no temporary folder."""
    bag = write_bag(sim_drive, tmp_path / "bag", BagSpec(fmt="ros1"))
    real = SessionWriter.add_frame_jpeg

    def interrupt_at_frame_10(self, *a, **k):
        if self.frames == 10:
            raise KeyboardInterrupt
        return real(self, *a, **k)

    monkeypatch.setattr(SessionWriter, "add_frame_jpeg", interrupt_at_frame_10)
    out = tmp_path / "sessions" / "imp"
    assert main(["import", "rosbag", str(bag), "--out", str(out), *_origin(sim_drive)]) == 130
    assert list((tmp_path / "sessions").iterdir()) == []


def test_existing_session_is_kept(sim_drive, tmp_path, capsys):
    """A failed import over an existing session leaves the session as it was."""
    bag = write_bag(sim_drive, tmp_path / "bag", BagSpec(fmt="ros1", spoil="no_xyz"))
    out = tmp_path / "sessions" / "imp"
    out.mkdir(parents=True)
    (out / "keep.txt").write_text("mine")
    assert main(["import", "rosbag", str(bag), "--out", str(out), "--overwrite", *_origin(sim_drive)]) == 1
    assert (out / "keep.txt").read_text() == "mine" and sorted(p.name for p in out.parent.iterdir()) == ["imp"]


def test_cli_process_prints_one_line(sim_drive, tmp_path):
    """The real console entry: stderr is one line, exit code 1."""
    bag = write_bag(sim_drive, tmp_path / "bag", BagSpec(fmt="ros1", spoil="no_camera"))
    r = subprocess.run([sys.executable, "-m", "navviz.cli", "import", "rosbag", str(bag), "--out",
                        str(tmp_path / "x"), "--origin", "30,120"], capture_output=True, text=True, cwd=ROOT,
                       env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert r.returncode == 1 and len(r.stderr.strip().splitlines()) == 1 and "no camera topic" in r.stderr
    assert r.stderr.startswith("navviz import: error: ")
