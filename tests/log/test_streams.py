"""Per-stream logging functions: write a temporary .rrd, read it back with rerun's reader."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pyproj
import pytest

from navviz.errors import NavvizError
from navviz.log import streams as S
from navviz.log.readback import STATIC, component_values, read_rrd
from navviz.log.recording import close_recording, new_recording
from navviz.session import Session


def _decode_png(blob: list[int] | bytes) -> np.ndarray:
    return cv2.imdecode(np.frombuffer(bytes(blob), np.uint8), cv2.IMREAD_UNCHANGED)


def test_per_frame_streams_round_trip(tmp_path: Path, tiny_session: Path) -> None:
    s = Session.open(tiny_session)
    out = tmp_path / "streams.rrd"
    rec = new_recording("t", rrd_path=out)
    S.log_calibration(rec, s.manifest.calibration)
    rng = np.random.default_rng(1)
    probs = rng.random((3, 64, 96)).astype(np.float32)
    for i in range(3):
        S.set_frame_time(rec, i, float(s.frame_stamp_s[i]))
        S.log_vehicle_pose(rec, s.pose_at_frames(np.array([i]))[0], s.manifest.georef)
        S.log_camera_image(rec, s.image_jpeg(i))
        S.log_path_prediction(rec, probs[i])
        S.log_metrics(rec, {"iou": 0.25 * i, "dyaw_deg": float("nan")})
    close_recording(rec)

    summary = read_rrd(out)
    assert summary.rows[S.VEHICLE] == {"frame": 3, "time": 3}
    assert summary.rows[S.CAMERA][STATIC] == 2  # Transform3D + Pinhole
    assert "metrics/dyaw_deg" not in summary.entities  # NaN is not logged as a value
    assert [v for _, v in component_values(out, "metrics/iou", "Scalars:scalars")] == [[0.0], [0.25], [0.5]]
    # the camera bytes are the session's JPEG, untouched
    blobs = component_values(out, S.CAMERA_IMAGE, "EncodedImage:blob")
    assert bytes(blobs[1][1][0]) == s.image_jpeg(1)
    # the probability PNG decodes back to the probability within quantisation
    prob_png = _decode_png(component_values(out, S.PATH_PROB, "EncodedImage:blob")[2][1][0])
    assert np.abs(prob_png / 255.0 - probs[2]).max() <= 0.5 / 255 + 1e-6
    # a pose: translation and the yaw quaternion
    x, y, z, yaw = s.pose_at_frames(np.array([2]))[0]
    (_, t), = [tv for tv in component_values(out, S.VEHICLE, "Transform3D:translation") if tv[0] == 2]
    np.testing.assert_allclose(t[0], [x, y, z], atol=1e-5)
    (_, q), = [tv for tv in component_values(out, S.VEHICLE, "Transform3D:quaternion") if tv[0] == 2]
    np.testing.assert_allclose(q[0], [0, 0, np.sin(yaw / 2), np.cos(yaw / 2)], atol=1e-6)


def test_time_timeline_uses_the_drive_stamps(tmp_path: Path, tiny_session: Path) -> None:
    s = Session.open(tiny_session)
    out = tmp_path / "time.rrd"
    rec = new_recording("t", rrd_path=out)
    for i in (0, 7):
        S.set_frame_time(rec, i, float(s.frame_stamp_s[i]))
        S.log_metrics(rec, {"m": float(i)})
    close_recording(rec)
    ns = [t for t, _ in component_values(out, "metrics/m", "Scalars:scalars", timeline="time")]
    np.testing.assert_allclose(np.array(ns) * 1e-9, s.frame_stamp_s[[0, 7]], atol=1e-6)


def test_log_event_lines(tmp_path: Path) -> None:
    out = tmp_path / "events.rrd"
    rec = new_recording("t", rrd_path=out)
    S.set_frame_time(rec, 4, 1.4)
    S.log_event(rec, "pin_added", frame=4, route_index=17)
    S.log_event(rec, "offset_changed", lateral_m=1.25, longitudinal_m=0.0)
    with pytest.raises(NavvizError):
        S.log_event(rec, "two words")
    close_recording(rec)
    texts = [v[0] for _, v in component_values(out, S.EVENTS, "TextLog:text")]
    assert texts == ["pin_added frame=4 route_index=17", "offset_changed lateral_m=1.250 longitudinal_m=0.000"]


def test_static_route_links_and_geo(tmp_path: Path) -> None:
    out = tmp_path / "static.rrd"
    rec = new_recording("t", rrd_path=out)
    route = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    S.log_route_points(rec, route, (30.0, 120.0))
    S.log_dtw_links(rec, route + [0.0, 1.0], route, every=1)
    close_recording(rec)
    (_, strips), = component_values(out, S.DTW_LINKS, "LineStrips3D:strips")
    assert len(strips) == 3
    np.testing.assert_allclose(strips[2], [[10, 11, 0.12], [10, 10, 0.12]], atol=1e-6)
    (_, geo), = component_values(out, S.GEO_ROUTE, "GeoLineStrings:line_strings")
    lat_lon = np.array(geo[0])
    # (10, 10) m is 14.142 m from the origin at bearing 45 deg on the WGS84 ellipsoid (pyproj's geodesic)
    az, _, dist = pyproj.Geod(ellps="WGS84").inv(lat_lon[0, 1], lat_lon[0, 0], lat_lon[2, 1], lat_lon[2, 0])
    assert abs(dist - np.hypot(10, 10)) < 1e-3 and abs(az - 45.0) < 1e-4


def test_cost_map_image_orientation() -> None:
    pot = np.zeros((4, 3), np.float32)  # x forward 4 cells, y left 3 cells
    pot[3, 2] = 1.0  # far ahead, leftmost
    img = S.cost_map_image(pot)
    assert img.shape == (4, 3, 3)
    bright = np.unravel_index(np.argmax(img.sum(2)), img.shape[:2])
    assert bright == (0, 0)  # top-left of the image: forward up, left on the left


def test_new_recording_needs_a_sink() -> None:
    with pytest.raises(NavvizError):
        new_recording("t")


def test_cost_map_mesh_subsampling(tmp_path: Path, tiny_session: Path) -> None:
    from navviz.costmap import build_cost_map, cost_map_mesh

    s = Session.open(tiny_session)
    prob = np.zeros((64, 96), np.float32)
    prob[40:, 30:66] = 1.0
    cm = build_cost_map(prob, s.laser(0), s.manifest.calibration)
    mesh = cost_map_mesh(cm)
    verts, faces, colors = S.grid_mesh(mesh.vertices, mesh.visual.vertex_colors, cm.potential.shape, 1)
    np.testing.assert_array_equal(np.sort(np.sort(faces, 1), 0), np.sort(np.sort(mesh.faces, 1), 0))
    X, Y = cm.potential.shape
    v3, f3, c3 = S.grid_mesh(mesh.vertices, mesh.visual.vertex_colors, (X, Y), 3)
    nx, ny = len(range(0, X, 3)), len(range(0, Y, 3))
    assert len(v3) == nx * ny and len(f3) == 2 * (nx - 1) * (ny - 1) and len(c3) == len(v3)
    np.testing.assert_allclose(v3[ny + 1], mesh.vertices[3 * Y + 3], atol=1e-6)  # grid (1, 1) = cell (3, 3)
    out = tmp_path / "mesh.rrd"
    rec = new_recording("t", rrd_path=out)
    S.log_cost_map(rec, cm, mesh, mesh_stride=3)
    close_recording(rec)
    (_, logged), = component_values(out, S.COST_MESH, "Mesh3D:vertex_positions", timeline="log_tick")
    assert len(logged) == len(v3)
