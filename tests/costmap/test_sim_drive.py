"""Labels, cost maps and plans on a short simulated drive, checked against its truth."""

from __future__ import annotations

from pathlib import Path

import pytest

from navviz.costmap import CostMapConfig
from navviz.frame import WEAK_LABEL, FrameStages, Probe, score_drive
from navviz.labels import check_labels
from navviz.session import Session
from navviz.sim import SimConfig, simulate


@pytest.fixture(scope="module")
def drive(tmp_path_factory: pytest.TempPathFactory) -> Session:
    cfg = SimConfig(frames=40, image_hw=(157, 324), laser_azimuth_steps=900, pedestrians=4, cars=2, cyclists=1)
    return Session.open(simulate(cfg, Path(tmp_path_factory.mktemp("sim")) / "drive"))


def test_labelled_path_pixels_are_drivable(drive: Session) -> None:
    res = check_labels(drive, range(0, drive.num_frames, 3))
    assert res.path_px > 5000
    assert res.share >= 0.98


def test_cost_maps_of_the_real_path_predict_the_human_and_plans_stay_clear(drive: Session) -> None:
    oracle = Probe(WEAK_LABEL)  # the weak label as the path
    rep = score_drive(FrameStages.open(drive), range(0, 16, 5), lambda i: oracle)
    s = rep.summary()
    assert s["prob_5m"] > 0.8 and s["prob_10m"] > 0.8  # the weak label is where the human drives
    assert rep.clear.all() and s["min_clearance_m"] >= 0.9
    assert s["dev_5m_median"] < 0.5
    # without the near-field rules the first metres are unknown (p = 0.5) and the NLL is worse
    bare_stages = FrameStages.open(drive, costmap_config=CostMapConfig(near_fill_m=0.0, ego_box_m=None))
    bare = score_drive(bare_stages, range(0, 16, 5), lambda i: oracle)
    assert bare.summary()["nll_5m"] > s["nll_5m"]
