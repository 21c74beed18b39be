"""Session round trip and the named error of every kind of malformed input."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from navviz.cli import main
from navviz.errors import SessionError
from navviz.session import Session, summary, validate
from navviz.session import layout as L


def test_round_trip(tiny_session: Path) -> None:
    s = Session.open(tiny_session)
    assert s.num_frames == 20
    img = s.image(3)
    assert img.shape == (64, 96, 3) and img.dtype == np.uint8
    scan = s.laser(5)
    assert scan.points_vehicle_m.dtype == np.float32 and scan.points_vehicle_m.shape[1] == 3
    assert len(scan.points_vehicle_m) == s.laser_offsets[6] - s.laser_offsets[5]
    assert s.pose_at_frames()[10, 0] == pytest.approx(5.0)
    assert s.truth_classes(0).shape == (64, 96)
    assert s.route.points_px.shape == (3, 2)
    assert s.manifest.georef.world_to_px(s.manifest.georef.px_to_world([[10, 20]]))[0] == pytest.approx([10, 20])
    info = summary(s)
    assert info["frames"] == 20 and info["km_driven"] == pytest.approx(0.0095, abs=1e-4)
    assert validate(tiny_session) == []


def _expect(folder: Path, fragment: str, name: str) -> None:
    errs = validate(folder)
    assert errs, "validator found nothing"
    assert all(isinstance(e, SessionError) for e in errs)
    assert any(name in str(e.path) and fragment in e.problem for e in errs), [str(e) for e in errs]


def test_truncated_jpeg(tiny_session: Path) -> None:
    p = tiny_session / L.CAMERA_IMAGE.format(index=7)
    p.write_bytes(p.read_bytes()[:200])
    _expect(tiny_session, "truncated", "000007.jpg")
    with pytest.raises(SessionError, match="000007.jpg"):
        Session.open(tiny_session).image(7)


def test_missing_file(tiny_session: Path) -> None:
    (tiny_session / L.GPS_ENU).unlink()
    _expect(tiny_session, "missing", "enu_m.npy")


def test_truncated_npy(tiny_session: Path) -> None:
    p = tiny_session / L.LASER_POINTS
    p.write_bytes(p.read_bytes()[:300])
    _expect(tiny_session, "truncated", "points.npy")


def test_wrong_dtype(tiny_session: Path) -> None:
    np.save(tiny_session / L.POSES, np.zeros((20, 4), np.float32))
    _expect(tiny_session, "dtype", "xyz_yaw.npy")


def test_wrong_shape(tiny_session: Path) -> None:
    np.save(tiny_session / L.POSES, np.zeros((20, 3)))
    _expect(tiny_session, "shape", "xyz_yaw.npy")


def test_nan_gps(tiny_session: Path) -> None:
    g = np.load(tiny_session / L.GPS_LAT_LON)
    g[1, 0] = np.nan
    np.save(tiny_session / L.GPS_LAT_LON, g)
    _expect(tiny_session, "NaN", "lat_lon.npy")


def test_counts_disagree(tiny_session: Path) -> None:
    np.save(tiny_session / L.FRAME_STAMPS, np.arange(19, dtype=np.float64))
    _expect(tiny_session, "shape", "stamp_s.npy")


def test_unknown_schema(tiny_session: Path) -> None:
    m = json.loads((tiny_session / L.MANIFEST).read_text())
    m["schema_version"] = 99
    (tiny_session / L.MANIFEST).write_text(json.dumps(m))
    _expect(tiny_session, "schema_version", "manifest.json")


def test_cli_one_line_error(tiny_session: Path, capsys: pytest.CaptureFixture[str]) -> None:
    broken = tiny_session.parent / "broken"
    shutil.copytree(tiny_session, broken)
    p = broken / L.CAMERA_IMAGE.format(index=2)
    p.write_bytes(p.read_bytes()[:100])
    assert main(["validate", str(broken)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "000002.jpg" in err[0] and "Traceback" not in err[0]
    assert main(["info", str(broken / "nope")]) == 1
    assert "not a session folder" in capsys.readouterr().err
    assert main(["info", "--json", str(tiny_session)]) == 0
    assert json.loads(capsys.readouterr().out)["frames"] == 20
