"""The route editor in a real browser: add points by clicking the map seen from above, move
one, undo, save (route + re-alignment written), reload in a new tab and see the saved route."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from factories import write_tiny_session
from uihelpers import browser, free_port, open_page  # noqa: F401

from navviz.route.drawn import route_history
from navviz.session import Session
from navviz.session import layout as L
from navviz.ui.app import build_app

pytestmark = pytest.mark.slow


def wait_for(cond, timeout_s: float = 90.0) -> None:  # noqa: ANN001
    t0 = time.time()
    while not cond():
        if time.time() - t0 > timeout_s:
            raise AssertionError("condition not reached in time")
        time.sleep(0.05)


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    r = tmp_path_factory.mktemp("routeedit")
    write_tiny_session(r / "drive", frames=40, h=314, w=648)
    return r


@pytest.fixture(scope="module")
def app(root):
    a = build_app(root, "drive", port=free_port())
    yield a
    a.stop()


def click_map(pg, dx_px: int, dy_px: int) -> None:  # noqa: ANN001
    """Click the 3D view at an offset from its centre (where the top view looks)."""
    box = pg.locator("canvas").first.bounding_box()
    pg.mouse.click(box["x"] + box["width"] / 2 + dx_px, box["y"] + box["height"] / 2 + dy_px)


def test_draw_move_undo_save_reload(app, browser, root) -> None:  # noqa: ANN001, F811
    pg, page = open_page(browser, app, width=1600, height=1000)
    draft = page.route_draft
    k0 = len(draft.points_xy_m)
    pg.get_by_label("Edit route by clicking", exact=True).check()
    wait_for(lambda: page.route_draft.enabled)
    pg.get_by_role("button", name="View from above (2D map)").click()
    pg.evaluate("() => new Promise(r => setTimeout(() => requestAnimationFrame(r), 1500))")

    # add two points: clicks up the screen are ahead of the vehicle (east), left is north
    # (the right of the view is under the control panel)
    click_map(pg, 0, -150)
    wait_for(lambda: len(page.route_draft.points_xy_m) == k0 + 1)
    click_map(pg, -120, -220)
    wait_for(lambda: len(page.route_draft.points_xy_m) == k0 + 2)
    a, b = page.route_draft.points_xy_m[-2:]
    assert b[0] > a[0] and b[1] > a[1]  # further east and further north, as clicked
    pg.get_by_text(f"{k0 + 2} points", exact=False).first.wait_for()

    # move the last point (it is selected), then undo the move
    from uihelpers import choose

    choose(pg, "Route click", "move selected")
    wait_for(lambda: page.route_draft.mode == "move selected")
    click_map(pg, -200, -60)
    wait_for(lambda: page.route_draft.message.startswith("moved point"))
    moved = page.route_draft.points_xy_m[-1].copy()
    assert len(page.route_draft.points_xy_m) == k0 + 2 and np.linalg.norm(moved - b) > 1.0
    pg.get_by_role("button", name="Undo route edit").click()
    wait_for(lambda: page.route_draft.message == "undo")
    np.testing.assert_allclose(page.route_draft.points_xy_m[-1], b)

    # save: the route file (revision 1, history) and a new alignment on it
    pg.get_by_role("button", name="Save route + re-align").click()
    wait_for(lambda: (root / "drive" / L.ROUTE).is_file() and json.loads((root / "drive" / L.ROUTE).read_text())
             .get("revision") == 1)
    s = Session.open(root / "drive")
    saved_xy = s.manifest.georef.px_to_world(s.route.points_px)
    np.testing.assert_allclose(saved_xy[-2:], [a, b], atol=1e-6)
    assert route_history(root / "drive") == [0, 1]
    wait_for(lambda: page.route_draft is not None and page.route_draft.revision == 1 and not page.route_draft.dirty)
    pg.get_by_text("saved route revision 1", exact=False).first.wait_for()

    # a new tab shows the saved route: its points and the route the alignment uses
    pg2, page2 = open_page(browser, app, width=1600, height=1000)
    np.testing.assert_allclose(page2.route_draft.points_xy_m, saved_xy)
    pg2.get_by_text(f"{k0 + 2} points", exact=False).first.wait_for()
    pg2.get_by_text("route revision 1", exact=False).first.wait_for()
    assert page2.state.ctx.rp.length_m == pytest.approx(
        float(np.sum(np.linalg.norm(np.diff(saved_xy, axis=0), axis=1))), abs=1e-6)
    pg2.close()
    pg.close()


def test_a_route_saved_in_another_tab_is_a_conflict(app, browser, root) -> None:  # noqa: ANN001, F811
    from navviz.route.drawn import route_revision, save_route

    pg, page = open_page(browser, app, width=1600, height=1000)
    rev = route_revision(root / "drive")
    s = Session.open(root / "drive")
    save_route(root / "drive", s.route, rev, "another tab")  # someone else saves meanwhile
    on_disk = (root / "drive" / L.ROUTE).read_bytes()
    pg.get_by_label("Edit route by clicking", exact=True).check()
    wait_for(lambda: page.route_draft.enabled)
    pg.get_by_role("button", name="Undo route edit").click()  # nothing to undo: still a clean draft
    page.route_draft.points_xy_m = page.route_draft.points_xy_m[:-1].copy()  # an edit (as a delete click)
    pg.get_by_role("button", name="Save route + re-align").click()
    pg.get_by_text("NOT saved, conflict", exact=False).first.wait_for()
    assert (root / "drive" / L.ROUTE).read_bytes() == on_disk
    pg.close()
