"""The route editor's draft without a browser: the click modes, snapping, undo / redo, import, save."""

from __future__ import annotations

import numpy as np
import pytest
from factories import write_tiny_session

from navviz.errors import MapError
from navviz.maps.roadgraph import RoadLine, build_road_graph, save_road_graph
from navviz.route import read_alignment
from navviz.route.align import AlignSettings, Pin
from navviz.route.drawn import RouteConflict, route_history, route_revision
from navviz.session import Session
from navviz.ui import route_edit


@pytest.fixture
def session(tmp_path):
    return Session.open(write_tiny_session(tmp_path / "d", frames=40))


def test_click_modes_and_undo_redo(session):
    d = route_edit.RouteDraft.of_session(session)
    assert len(d.points_xy_m) == 3 and d.revision == 0 and d.graph is None
    d.click(np.array([50.0, 2.0]))  # add at end
    assert d.points_xy_m[-1].tolist() == [50.0, 2.0] and d.selected == 3
    d.mode = "insert"
    d.click(np.array([5.0, 3.0]))  # between points 0 (0, 0) and 1 (20, 0)
    assert d.points_xy_m[1].tolist() == [5.0, 3.0] and len(d.points_xy_m) == 5
    d.mode = "select"
    d.click(np.array([39.0, 1.0]))
    assert d.selected == 3
    d.mode = "move selected"
    d.click(np.array([41.0, -4.0]))
    assert d.points_xy_m[3].tolist() == [41.0, -4.0]
    d.mode = "delete nearest"
    d.click(np.array([5.5, 3.0]))
    assert len(d.points_xy_m) == 4 and [5.0, 3.0] not in d.points_xy_m.tolist()
    d.step_back()
    assert [5.0, 3.0] in d.points_xy_m.tolist()
    d.step_back(forward=True)
    assert len(d.points_xy_m) == 4 and d.dirty and len(d.undo) == 4


def test_clicks_snap_to_the_road_graph(session):
    graph = build_road_graph([RoadLine(np.array([1, 2]), np.array([[0.0, 5.0], [60.0, 5.0]]), 7.0)])
    save_road_graph(session.folder, graph)
    d = route_edit.RouteDraft.of_session(Session.open(session.folder))
    assert d.click(np.array([30.0, 12.0])).endswith("(snapped to a road)")
    np.testing.assert_allclose(d.points_xy_m[-1], [30.0, 5.0])
    d.click(np.array([30.0, 40.0]))  # 35 m away: no road near, left where clicked
    np.testing.assert_allclose(d.points_xy_m[-1], [30.0, 40.0])
    d.snap = False
    d.click(np.array([31.0, 6.0]))
    np.testing.assert_allclose(d.points_xy_m[-1], [31.0, 6.0])


def test_save_realigns_keeps_fitting_pins_and_reports_a_conflict(session):
    d = route_edit.RouteDraft.of_session(session)
    d.mode = "move selected"
    d.selected = 2
    d.click(np.array([40.0, 12.0]))  # bend the end of the route north
    saved = route_edit.save(d, session, (Pin(4, 2), Pin(36, 18)), AlignSettings())
    assert saved.route_revision == 1 and route_history(session.folder) == [0, 1]
    assert [p.frame for p in saved.realigned.kept] == [4] and [p.frame for p in saved.realigned.dropped] == [36]
    assert "dropped 1: 36→18" in d.message and not d.dirty
    al, _ = read_alignment(session.folder)
    assert al.pins == saved.realigned.kept
    stale = route_edit.RouteDraft.of_session(session)  # a second tab, opened before the save
    stale.revision = 0
    stale.click(np.array([50.0, 0.0]))
    before = (session.folder / "route" / "route.json").read_bytes()
    with pytest.raises(RouteConflict):
        route_edit.save(stale, session, (), AlignSettings())
    assert (session.folder / "route" / "route.json").read_bytes() == before and route_revision(session.folder) == 1


def test_import_and_bad_imports(session):
    d = route_edit.RouteDraft.of_session(session)
    d.import_file("drawn.csv", b"x_m,y_m\n0,1\n30,1\n", session)
    np.testing.assert_allclose(d.points_xy_m, [[0, 1], [30, 1]]) and d.dirty
    with pytest.raises(MapError, match="drawn.csv: .*outside the map"):
        d.import_file("drawn.csv", b"x_m,y_m\n0,1\n3000,1\n", session)
    with pytest.raises(MapError, match="bad.gpx"):
        d.import_file("bad.gpx", b"<gpx><trk>", session)
    d.points_xy_m = d.points_xy_m[:1]
    with pytest.raises(MapError, match="at least 2 distinct points"):
        route_edit.save(d, session, (), AlignSettings())
    assert route_revision(session.folder) == 0
