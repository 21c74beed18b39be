"""The 3D view is light for a browser without a GPU (issue 21, speed): the cost map is painted
on the ground by default, its height field is one tick away ("Cost map relief"), and a step
reaches the page as two batches, the panels and 2D views first, so the camera image is
painted without waiting for the 3D scene's render.

Each test drives one tab of Debian's Chromium (Playwright) on a drive written here.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from uihelpers import app, browser, geometric_tab, sessions_root, wait_for  # noqa: F401

pytestmark = pytest.mark.slow

# every batch of messages the page's websocket worker hands to the page: its message types
_BATCHES = """(() => {
  window.__batches = [];
  const W0 = window.Worker;
  window.Worker = function (...a) {
    const w = new W0(...a);
    w.addEventListener('message', (ev) => {
      const d = ev.data;
      if (d && d.type === 'message_batch') window.__batches.push(d.messages.map((m) => [m.type, m.uuid || '']));
    });
    return w;
  };
  window.Worker.prototype = W0.prototype;
})();"""


@pytest.fixture()
def tab(app, browser) -> Iterator[tuple]:  # noqa: ANN001, F811
    with geometric_tab(browser, app, init_script=_BATCHES) as t:
        yield t


def test_a_step_sends_the_2d_views_before_the_3d_scene(tab) -> None:  # noqa: ANN001
    """After a step the page receives the new camera image in a batch of GUI updates only, and
    the 3D scene's updates in a later batch. (Other batches may come between or before: a late
    weak label redraws the metrics, the route editor updates its own panel.)"""
    pg, page = tab
    camera = page.h.views.camera._impl.uuid
    for _ in range(3):  # three steps: each one split
        k = pg.evaluate("() => window.__batches.length")
        frame = page.state.frame
        pg.get_by_role("button", name="step ▶").click()
        wait_for(lambda frame=frame: page.state.frame == frame + 1)
        assert page.refresher.wait_drawn(page.state.revision, 60)
        pg.wait_for_function(
            f"c => window.__batches.slice({k}).some(b => b.some(m => m[1] === c))"
            f" && window.__batches.slice({k}).some(b => b.some(m => m[0] === 'SceneNodeUpdateMessage'))",
            arg=camera, timeout=30_000)
        batches = pg.evaluate(f"() => window.__batches.slice({k})")
        with_camera = next(i for i, b in enumerate(batches) if any(m[1] == camera for m in b))
        assert all(m[0] == "GuiUpdateMessage" for m in batches[with_camera]), \
            f"the camera image came with other messages: {[m[0] for m in batches[with_camera]]}"
        assert any(m[0] == "SceneNodeUpdateMessage" for b in batches[with_camera + 1:] for m in b), \
            f"no scene update after the camera image: {[[m[0] for m in b] for b in batches]}"


def test_cost_map_relief_is_a_tick_away(tab) -> None:  # noqa: ANN001
    """By default the cost map is painted on the ground: no height-field node, and the route,
    future and planned lines are painted there too (their 3D nodes hidden). Ticking "Cost map
    relief" in the page adds the height field and shows the 3D lines; unticking removes it."""
    pg, page = tab
    h = page.h.scene
    assert h.costmap is None
    assert not any(n.visible for n in (h.future, h.planned, h.route))
    pg.get_by_text("3D view", exact=True).click()
    pg.get_by_label("Cost map relief", exact=True).check()
    wait_for(lambda: page.state.toggles.relief)
    assert page.refresher.wait_drawn(page.state.revision, 60)
    assert h.costmap is not None and len(h.costmap.points) == page.last_result.cost_map.cost.size
    assert all(n.visible for n in (h.future, h.planned, h.route))
    pg.get_by_label("Cost map relief", exact=True).uncheck()
    wait_for(lambda: not page.state.toggles.relief)
    assert page.refresher.wait_drawn(page.state.revision, 60)
    assert h.costmap is None and not h.future.visible
