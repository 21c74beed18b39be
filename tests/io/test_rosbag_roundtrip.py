"""The key promise of the importer: a drive written out as a ROS bag and imported loses nothing.

A simulated drive is written with rosbags' own writers (ROS 1, ROS 2 sqlite3, ROS 2 MCAP, plain
MCAP) in the laser's own frame and the camera optical frame with /tf_static, then imported.
Tolerances: poses 1e-9 m / rad; laser points 1e-4 m (float32 through the laser frame and back);
calibration 1e-9; GPS 1 mm; images byte-identical (JPEG passes through); weak labels IoU >= 0.99;
the predicted path of a frame (shipped weights, route re-read from GeoJSON) IoU >= 0.9.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyproj
import pytest
from bagfactory import BagSpec, write_bag

from navviz.io.rosbag import RosbagOptions, import_rosbag
from navviz.labels.weak import weak_label
from navviz.maps.geodesy import LocalFrame
from navviz.session import Session, validate

GEOD = pyproj.Geod(ellps="WGS84")


def _import(sim: Path, tmp: Path, spec: BagSpec, **opts) -> tuple[Session, Session, dict]:
    bag = write_bag(sim, tmp / f"bag_{spec.fmt}", spec)
    orig = Session.open(sim)
    if "origin_lat_lon" not in opts and not spec.rtk:
        opts["origin_lat_lon"] = orig.manifest.georef.origin_lat_lon
    got = import_rosbag(bag, tmp / "imported", RosbagOptions(**opts))
    return orig, Session.open(tmp / "imported"), got


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


@pytest.mark.parametrize("fmt", ["ros1", "ros2-sqlite3", "ros2-mcap", "mcap"])
def test_bag_round_trip_loses_nothing(sim_drive, tmp_path, fmt):
    orig, imp, got = _import(sim_drive, tmp_path, BagSpec(fmt=fmt))
    assert got["frames"] == orig.num_frames and validate(imp.folder) == []
    m = imp.manifest
    assert m.provenance.kind == "import" and m.provenance.params["topics"]["laser"] == "/velodyne_points"
    assert m.provenance.params["ring"] == "from the cloud"
    np.testing.assert_array_equal(imp.frame_stamp_s, orig.frame_stamp_s)
    np.testing.assert_allclose(imp.poses_xyz_yaw, orig.poses_xyz_yaw, atol=1e-9)
    oc, ic = orig.manifest.calibration, m.calibration
    for name in ("K", "dist", "T_vehicle_camera", "T_vehicle_laser"):
        np.testing.assert_allclose(getattr(ic, name), getattr(oc, name), atol=1e-9, err_msg=name)
    assert ic.image_hw == oc.image_hw
    for i in range(orig.num_frames):
        a, b = orig.laser(i), imp.laser(i)
        assert len(a.points_vehicle_m) == len(b.points_vehicle_m)
        assert np.abs(a.points_vehicle_m - b.points_vehicle_m).max() < 1e-4
        np.testing.assert_array_equal(a.intensity, b.intensity)
        np.testing.assert_array_equal(a.ring, b.ring)
        assert imp.image_jpeg(i) == orig.image_jpeg(i)
    np.testing.assert_allclose(imp.gps_lat_lon, orig.gps_lat_lon, atol=1e-12)
    assert np.abs(imp.gps_enu_m - orig.gps_enu_m).max() < 1e-3
    for i in (0, 15, 30):
        assert _iou(weak_label(orig, i).path_mask, weak_label(imp, i).path_mask) >= 0.99


def test_raw_images_float64_clouds_and_tf_chain(sim_drive, tmp_path):
    """sensor_msgs/Image (bgr8), float64 PointCloud2 and poses from /tf map -> odom -> base_link."""
    orig, imp, _ = _import(sim_drive, tmp_path, BagSpec(fmt="ros2-mcap", raw_image="bgr8", float64=True,
                                                         pose_via_tf=True))
    np.testing.assert_allclose(imp.poses_xyz_yaw, orig.poses_xyz_yaw, atol=1e-6)
    assert imp.manifest.provenance.params["pose_source"].startswith("/tf map")
    assert np.abs(orig.laser(7).points_vehicle_m - imp.laser(7).points_vehicle_m).max() < 1e-4
    diff = np.abs(orig.image(7).astype(int) - imp.image(7).astype(int))
    assert diff.mean() < 3.0  # decoded, then re-encoded at JPEG quality 90


def test_origin_fitted_to_rtk_fixes(sim_drive, tmp_path):
    """Without --origin, the pose frame is placed by an RTK NavSatFix; every pose lands within 1 cm."""
    orig, imp, _ = _import(sim_drive, tmp_path, BagSpec(fmt="ros1", rtk=True), topics={"rtk": "/rtk/fix"})
    assert imp.manifest.provenance.params["origin"] == "fitted to rtk"
    a = LocalFrame(*orig.manifest.georef.origin_lat_lon).to_lat_lon(orig.poses_xyz_yaw[:, :2])
    b = LocalFrame(*imp.manifest.georef.origin_lat_lon).to_lat_lon(imp.poses_xyz_yaw[:, :2])
    _, _, err_m = GEOD.inv(a[:, 1], a[:, 0], b[:, 1], b[:, 0])
    assert err_m.max() < 0.01
    for i in (0, 20):  # scans are moved by relative poses, whatever frame the poses are placed in
        assert np.abs(orig.laser(i).points_vehicle_m - imp.laser(i).points_vehicle_m).max() < 1e-4


def test_cloud_without_ring_says_so(sim_drive, tmp_path):
    """A PointCloud2 without a ring field: points kept, ring 0, and the manifest says it is absent."""
    orig, imp, _ = _import(sim_drive, tmp_path, BagSpec(fmt="ros1", no_ring=True))
    assert imp.manifest.provenance.params["ring"] == "absent (0)"
    a, b = orig.laser(3), imp.laser(3)
    assert np.abs(a.points_vehicle_m - b.points_vehicle_m).max() < 1e-4 and a.ring.any()
    assert not b.ring.any()


def test_predicted_path_matches(sim_drive, tmp_path):
    """The shipped model predicts the same path on a frame of the imported drive, whose route was
    written to GeoJSON and read back (resampled, heading labels recomputed)."""
    from navviz.model.predictor import Predictor
    from navviz.route import align_session, frame_instruction

    orig = Session.open(sim_drive)
    frame = LocalFrame(*orig.manifest.georef.origin_lat_lon)
    ll = frame.to_lat_lon(orig.manifest.georef.px_to_world(orig.route.points_px))
    route_file = tmp_path / "route.geojson"
    route_file.write_text(json.dumps({"type": "LineString", "coordinates": ll[:, ::-1].tolist()}))
    _, imp, _ = _import(sim_drive, tmp_path, BagSpec(fmt="ros2-sqlite3"), route_file=route_file)
    weights = Path(__file__).parents[2] / "navviz" / "weights" / "basic.safetensors"
    pred = Predictor.load(weights)
    for s in (orig, imp):
        s.alignment = align_session(s)
    k = 20
    paths = [pred.predict(s.image(k), frame_instruction(s, s.alignment, k).image) > 0.5 for s in (orig, imp)]
    assert paths[0].sum() > 50  # the model does predict a path here
    assert _iou(*paths) >= 0.9
