"""The Study tab's core: junctions of the route, worst and missed frames of a scan."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from navviz.ui.pipeline import Probe
from navviz.ui.study import Junction, ScanResult, route_junctions, scan_frames


def l_route(turn: float) -> np.ndarray:
    """(n, 2) route points every metre: 40 m east, then 40 m turning by ``turn`` rad."""
    a = np.stack([np.arange(40.0), np.zeros(40)], 1)
    d = np.array([np.cos(turn), np.sin(turn)])
    return np.r_[a, a[-1] + d * np.arange(1.0, 41.0)[:, None]]


def test_route_junctions_find_each_turn_with_its_side_and_frame() -> None:
    for turn, side in ((np.pi / 2, "left"), (-np.pi / 2, "right")):
        xy = l_route(turn)
        route_index = np.repeat(np.arange(len(xy)), 2)  # two frames per route point
        ctx = SimpleNamespace(rp=SimpleNamespace(xy_m=xy), alignment=SimpleNamespace(route_index=route_index))
        js = route_junctions(ctx)
        assert len(js) == 1, js
        j = js[0]
        assert isinstance(j, Junction) and abs(j.route_index - 39) <= 2
        assert j.frame == int(np.flatnonzero(route_index >= j.route_index)[0])
        assert side in j.label and abs(abs(j.turn_deg) - 90) < 15
    straight = SimpleNamespace(rp=SimpleNamespace(xy_m=l_route(0.0)),
                               alignment=SimpleNamespace(route_index=np.arange(80)))
    assert route_junctions(straight) == []


def test_scan_worst_and_missed_frames() -> None:
    frames = np.array([0, 5, 10, 15, 20])
    scan = ScanResult(Probe(), frames, {"iou": np.array([0.8, np.nan, 0.1, 0.5, 0.3]),
                                        "cover_rate": np.array([0.9, np.nan, 0.2, 0.6, 0.4]),
                                        "dyaw_deg": np.zeros(5), "nll_5m": np.zeros(5)})
    assert scan.worst(2) == [(10, 0.1), (20, 0.3)]
    assert [f for f, _ in scan.missed()] == [10, 20]
    assert list(scan_frames(40)) == list(range(40)) and len(scan_frames(550)) <= 120
