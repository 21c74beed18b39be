"""A tiny simulated drive: a valid session, deterministic, with its truth files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from navviz.cli import main
from navviz.session import Session, validate
from navviz.session import layout as L
from navviz.sim import SimConfig, SimConfigError, simulate

TINY = dict(frames=25, image_hw=(48, 96), laser_azimuth_steps=180, cars=4, cyclists=1, pedestrians=5)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    root = tmp_path_factory.mktemp("sim")
    cfg = SimConfig(route="demo", drive_seed=1, **TINY)
    return simulate(cfg, root / "a"), simulate(cfg, root / "b")


def test_tiny_drive_is_a_valid_session(tiny):
    folder = tiny[0]
    assert validate(folder, decode_every=1) == []
    s = Session.open(folder)
    assert s.num_frames == 25 and s.manifest.calibration.image_hw == (48, 96)
    assert s.image(0).shape == (48, 96, 3)
    assert s.truth_classes(3).shape == (48, 96)
    assert s.truth_route_s_m is not None and np.all(np.diff(s.truth_route_s_m) >= 0)
    assert s.manifest.provenance.params["route"] == "demo"
    assert len(s.gps_stamp_s) == pytest.approx(25 / 10 * 2, abs=1)
    assert len(s.route.points_px) >= 2


def test_same_seeds_same_bytes(tiny):
    a, b = tiny
    for rel in (L.LASER_POINTS, L.POSES, L.GPS_ENU, L.GPS_LAT_LON, L.ROUTE, L.MAP_IMAGE, L.TRUTH_ROUTE_S,
                L.CAMERA_IMAGE.format(index=7), L.TRUTH_CLASSES.format(index=7), L.TRUTH_JUNCTIONS):
        assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel


def test_other_drive_seed_other_drive(tmp_path, tiny):
    c = simulate(SimConfig(route="demo", drive_seed=2, **TINY), tmp_path / "c")
    a = tiny[0]
    assert (a / L.CAMERA_IMAGE.format(index=7)).read_bytes() != (c / L.CAMERA_IMAGE.format(index=7)).read_bytes()
    assert not np.array_equal(np.load(a / L.GPS_ENU), np.load(c / L.GPS_ENU))


def test_junction_truth_of_a_full_demo_drive(world):
    from navviz.sim import drive, junction_truth

    d = drive(world, SimConfig(route="demo"))
    j = junction_truth(d.path, d.s_m)
    assert [x["taken"] for x in j][:3] == ["straight", "left", "straight"]
    assert {len(x["options"]) for x in j} >= {2, 3}  # a T-junction and a crossroad
    for x in j:
        assert x["taken"] in x["options"]
        assert 9.0 < x["s_m"] - d.s_m[x["frame"]] <= 12.5
    json.dumps(j)


def test_bad_config_and_cli(tmp_path, capsys):
    with pytest.raises(SimConfigError):
        SimConfig(route="moon")
    with pytest.raises(SimConfigError):
        SimConfig(gps_noise_sigma_m=-1.0)
    rc = main(["simulate", "--route", "demo", "--frames", "1", "--out", str(tmp_path / "x")])
    assert rc == 1 and "frames" in capsys.readouterr().err
