"""KITTI raw import: a simulated drive written in the devkit's layout comes back unchanged.

Tolerances: poses 1 mm / 1e-9 rad (through WGS84 lat/lon and pyproj), laser points 1e-4 m,
calibration 1e-9, images within JPEG re-encoding (mean |diff| < 3), weak labels IoU >= 0.99.
"""

from __future__ import annotations

import numpy as np
import pytest
from kittifactory import write_kitti

from navviz.io.errors import ImportInputError
from navviz.io.kitti import KittiOptions, import_kitti
from navviz.io.output import GpsNoise
from navviz.labels.weak import weak_label
from navviz.maps.geodesy import LocalFrame
from navviz.session import Session, validate


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


def test_kitti_round_trip(sim_drive, tmp_path):
    drive, velo_h = write_kitti(sim_drive, tmp_path / "kitti")
    n = import_kitti(drive, tmp_path / "imp", KittiOptions(velodyne_height_m=velo_h, gps_noise=GpsNoise(seed=4)))
    orig, imp = Session.open(sim_drive), Session.open(tmp_path / "imp")
    assert n == orig.num_frames and validate(imp.folder) == []
    assert imp.manifest.provenance.kind == "import" and imp.manifest.provenance.params["gps"]["seed"] == 4
    # poses: compare on the globe (the import's origin is the first OXTS fix)
    a = LocalFrame(*orig.manifest.georef.origin_lat_lon).to_lat_lon(orig.pose_at_frames()[:, :2])
    b = LocalFrame(*imp.manifest.georef.origin_lat_lon).to_lat_lon(imp.poses_xyz_yaw[:, :2])
    back = LocalFrame(*orig.manifest.georef.origin_lat_lon).to_enu(b)
    assert np.abs(back - LocalFrame(*orig.manifest.georef.origin_lat_lon).to_enu(a)).max() < 1e-3
    dyaw = (imp.poses_xyz_yaw[:, 3] - orig.pose_at_frames()[:, 3] + np.pi) % (2 * np.pi) - np.pi
    assert np.abs(dyaw).max() < 1e-9
    oc, ic = orig.manifest.calibration, imp.manifest.calibration
    for name in ("K", "T_vehicle_camera", "T_vehicle_laser"):
        np.testing.assert_allclose(getattr(ic, name), getattr(oc, name), atol=1e-9, err_msg=name)
    assert ic.image_hw == oc.image_hw
    for i in (0, 11, 39):
        pa, pb = orig.laser(i), imp.laser(i)
        assert np.abs(pa.points_vehicle_m - pb.points_vehicle_m).max() < 1e-4
        assert np.abs(pa.intensity.astype(int) - pb.intensity.astype(int)).max() <= 1
        assert np.abs(orig.image(i).astype(int) - imp.image(i).astype(int)).mean() < 3.0
    for i in (0, 20):
        assert _iou(weak_label(orig, i).path_mask, weak_label(imp, i).path_mask) >= 0.99


def test_ring_follows_elevation(sim_drive, tmp_path):
    drive, velo_h = write_kitti(sim_drive, tmp_path / "kitti")
    import_kitti(drive, tmp_path / "imp", KittiOptions(velodyne_height_m=velo_h))
    sc = Session.open(tmp_path / "imp").laser(5)
    T = np.linalg.inv(Session.open(tmp_path / "imp").manifest.calibration.T_vehicle_laser)
    p = sc.points_vehicle_m @ T[:3, :3].T + T[:3, 3]
    elev = np.arctan2(p[:, 2], np.hypot(p[:, 0], p[:, 1]))
    order = np.argsort(-elev)
    assert np.all(np.diff(sc.ring[order].astype(int)) >= 0) and sc.ring.max() <= 63


def test_missing_calibration_is_named(sim_drive, tmp_path):
    drive, _ = write_kitti(sim_drive, tmp_path / "kitti", skip="calib_cam_to_cam")
    with pytest.raises(ImportInputError, match="calib_cam_to_cam.txt: missing calibration file"):
        import_kitti(drive, tmp_path / "imp")
    assert not (tmp_path / "imp").exists()
