"""A short closed-loop run: the oracle completes its route, a planner without a cost map's path
does not; the run is a session; bad input stops with a clear message."""

from __future__ import annotations

import json

import numpy as np
import pytest
from drive_configs import tiny

from navviz.drive import DriveError, run_drive
from navviz.drive.loop import ClosedLoop
from navviz.session import Session


def test_oracle_completes_the_route(oracle_run) -> None:
    r = oracle_run
    assert r.status == "completed" and not r.partial
    s = r.score
    assert s.completed and s.completion_pct == pytest.approx(100.0)
    assert s.interventions == 0 and s.wrong_turns == 0
    assert s.collisions_pedestrian == 0 and s.collisions_building == 0
    assert s.mean_speed_mps > 3.0


def test_blank_planner_does_not_complete_it() -> None:
    r = run_drive(tiny(model="blank"))
    s = r.score
    assert not s.completed
    assert s.interventions >= 1  # the safety driver had to put it back on the route
    assert s.completion_pct < 90.0
    assert any(ev["kind"] == "intervention" for ev in r.events)


def test_the_run_is_a_session_with_the_decisions(oracle_run) -> None:
    folder = oracle_run.folder
    session = Session.open(folder)
    steps = len(oracle_run.steps)
    assert session.manifest.counts.frames == steps
    assert session.image(0).shape == (48, 96, 3)
    poses = np.asarray(session.poses_xyz_yaw)
    assert np.allclose(poses[-1, :2], oracle_run.steps[-1].xy_m)
    plans = np.load(folder / "drive/plan_vehicle_m.npy")
    assert plans.shape == (steps, 128, 2)
    assert np.isfinite(plans[:, 0]).all() and np.allclose(plans[:, 0], 0.0)  # every plan starts at the vehicle
    cmd = np.load(folder / "drive/command.npy")
    assert cmd.shape == (steps, 2) and cmd[:, 0].max() > 3.0
    est = np.load(folder / "drive/estimate_xy_m.npy")
    gps_err = np.linalg.norm(est - poses[:, :2], axis=1)
    assert 0.05 < np.median(gps_err) < 15.0  # the vehicle only knew where it was to GPS accuracy
    summary = json.loads((folder / "drive/summary.json").read_text())
    assert summary["status"] == "completed" and summary["score"]["completed"] is True


def test_unknown_model_is_refused_before_the_world_is_built() -> None:
    with pytest.raises(DriveError, match="'nope' is not a shipped model"):
        ClosedLoop(tiny(model="nope"))


@pytest.mark.parametrize("route, why", [("0,0;2,2", "no road from \\(0, 0\\) to \\(2, 2\\)"),
                                        ("0,0;9,9", "no junction \\(9, 9\\)"), ("north", "expected one of"),
                                        ("0,0;0,1;0,0", "a U-turn at \\(0, 1\\)")])
def test_a_route_that_cannot_be_planned(route: str, why: str) -> None:
    with pytest.raises(DriveError, match=why):
        ClosedLoop(tiny(model="oracle", route=route))


def test_export_rrd_logs_the_planner_choices(oracle_run, tmp_path) -> None:
    from navviz.drive.record import DriveStreams
    from navviz.log.drive_streams import DRIVE_ESTIMATE, DRIVE_PLAN
    from navviz.log.export import export_session
    from navviz.log.readback import read_rrd

    folder = oracle_run.folder
    drive = DriveStreams.open(folder)
    assert drive is not None and len(drive.plan(0)) > 10
    from navviz.log.stages import ExportConfig

    n = 12
    export_session(folder, tmp_path / "run.rrd", ExportConfig(frames=(0, n), products=False))
    summary = read_rrd(tmp_path / "run.rrd")
    assert summary.rows[DRIVE_PLAN]["frame"] == n
    assert summary.rows[DRIVE_ESTIMATE]["frame"] == n


def test_cli_one_line_errors(capsys) -> None:
    from navviz.cli import main

    assert main(["drive", "--model", "nope", "--max-s", "1"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'nope' is not a shipped model" in err[0]
    assert main(["drive", "--model", "oracle", "--route", "0,0;2,2"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot be planned in world 0: no road from (0, 0) to (2, 2)" in err[0]


def test_leaving_the_map_keeps_the_partial_run_marked(tmp_path) -> None:
    # west along (1,0) -> (0,0), where the road bends north; with no path information and nobody
    # to take over, the vehicle drives straight on, over the grass, off the map (with the
    # evaluation's prior for unseen cells, 0.5: at the drive's 0.2 a blank cost map costs more
    # per metre than stopping, and the vehicle stops)
    out = tmp_path / "lost"
    r = run_drive(tiny(model="blank", route="1,0;0,0;0,1", start_m=95.0, interventions=False, max_s=30.0,
                       unseen_p=0.5), out)
    assert r.status == "left_map" and r.partial
    assert r.score.off_road_s > 2.0 and not r.score.completed
    summary = json.loads((out / "drive/summary.json").read_text())
    assert summary["partial"] is True and summary["status"] == "left_map"
    assert Session.open(out).manifest.counts.frames == len(r.steps)  # what it drove is a readable session


def test_the_web_tool_core_replays_the_run(oracle_run) -> None:
    from navviz.ui import pipeline

    ctx = pipeline.DriveContext.open(Session.open(oracle_run.folder))
    res = pipeline.compute_frame(ctx, 5, pipeline.Probe(variant="geometric"))
    assert res.image.shape == (48, 96, 3) and res.cost_map is not None
    assert np.isfinite(res.metrics["gps_error_m"])


def test_the_planner_prior_for_unseen_cells_is_the_runs_own() -> None:
    """``unseen_p`` is the cost map's prior for cells nobody has seen, in the run's own stages
    (the evaluation keeps 0.5): a step's cost map gives its unseen cells -log(p + eps) (more
    near a laser obstacle, whose kernel lowers the potential around it)."""
    loop = ClosedLoop(tiny(model="oracle", unseen_p=0.2))
    assert loop.live.stages.costmaps.config.p_unknown == 0.2
    loop.step(0, None)
    cm = loop.last.cost_map
    assert cm is not None and (~cm.known).any()
    unseen = cm.cost[~cm.known]
    assert np.median(unseen) == pytest.approx(-np.log(0.2 + cm.config.eps), rel=1e-5)
    assert (unseen >= -np.log(0.2 + cm.config.eps) - 1e-5).all()
    with pytest.raises(DriveError, match="unseen_p"):
        tiny(unseen_p=1.5)


def test_runs_recorded_before_the_prior_existed_read_back_with_the_old_prior() -> None:
    old = tiny().to_dict()
    del old["unseen_p"]
    assert type(tiny()).from_dict(old).unseen_p == 0.5


def test_the_planner_stop_cost_is_the_runs_own() -> None:
    """``stop_cost_per_m`` reaches the planner of the run's stages and its recorded config;
    runs recorded before it existed read back with the planner's old 5."""
    loop = ClosedLoop(tiny(model="oracle", stop_cost_per_m=12.5))
    assert loop.live.stages.planner.stop_cost_per_m == 12.5
    loop.step(0, None)
    assert loop.last is not None and loop.last.plan is not None
    assert ClosedLoop(tiny(model="oracle")).live.stages.planner.stop_cost_per_m == type(tiny()).stop_cost_per_m
    old = tiny().to_dict()
    del old["stop_cost_per_m"]
    assert type(tiny()).from_dict(old).stop_cost_per_m == 5.0
    with pytest.raises(DriveError, match="stop_cost_per_m"):
        tiny(stop_cost_per_m=-1.0)


def test_the_instruction_is_turned_to_the_compass_or_to_the_route() -> None:
    """``heading``: "compass" turns the instruction to the vehicle's yaw plus the compass error,
    "route" to the drawn route's heading at the progress estimate (the earlier reports')."""
    loop = ClosedLoop(tiny(model="oracle", heading="compass", compass_bias_deg=5.0))
    route = ClosedLoop(tiny(model="oracle", heading="route"))
    for lp in (loop, route):
        for i in range(12):
            lp.step(i, None)
    a = loop.live.stages.alignment
    poses = loop.live.session.pose_buffer
    err = np.angle(np.exp(1j * (a.heading_rad[:12] - poses[:12, 3])))
    assert np.allclose(err, loop.compass.error_rad[:12], atol=1e-9) and np.abs(err).max() > 0
    ra, rp = route.live.stages.alignment, route.tracker.route
    k = np.clip(np.searchsorted(rp.s_m, ra.s_m[:12], side="right") - 1, 0, len(rp) - 1)
    assert np.allclose(ra.heading_rad[:12], rp.heading_rad[k])  # the route's heading at each step's estimate
    assert route.last is not None and route.last.instruction.heading_rad == pytest.approx(ra.heading_rad[11])
    assert loop.last is not None and loop.last.instruction.heading_rad == pytest.approx(a.heading_rad[11])
    with pytest.raises(DriveError, match="heading"):
        tiny(heading="north")


def test_runs_recorded_before_the_compass_read_back_with_the_route_heading() -> None:
    old = tiny().to_dict()
    for k in ("heading", "compass_bias_deg", "compass_noise_deg"):
        del old[k]
    cfg = type(tiny()).from_dict(old)
    assert (cfg.heading, cfg.compass_bias_deg, cfg.compass_noise_deg) == ("route", 0.0, 0.0)


def test_the_default_model_drives_on_the_mean_path_of_its_two_networks() -> None:
    """``rand_navi_ens`` (the default): each step's path probability is the mean of what
    rand_navi and rand_navi_proc predict from the step's own image and instruction."""
    from navviz.model import ENSEMBLES, Predictor, shipped_weights

    cfg = tiny()
    assert cfg.model == "rand_navi_ens"
    loop = ClosedLoop(cfg)
    for i in range(3):
        loop.step(i, None)
    last = loop.last
    assert last is not None and last.path_prob is not None
    members = [Predictor.load(shipped_weights(m)) for m in ENSEMBLES[cfg.model]]
    each = [m.predict(last.inputs.image, last.instruction.image) for m in members]
    assert np.abs(each[0] - each[1]).mean() > 1e-3  # two different networks
    np.testing.assert_allclose(last.path_prob, (each[0] + each[1]) / 2, atol=2e-3)


def test_an_ensemble_takes_no_weights_folder(tmp_path) -> None:
    with pytest.raises(DriveError, match="ensemble of the shipped rand_navi, rand_navi_proc"):
        ClosedLoop(tiny(weights=str(tmp_path)))
