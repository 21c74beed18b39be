"""The web tool in a real browser (issue 21): the arrow keys step the timeline and leave the
3D camera alone; the 3D polylines show their colours on a tab's first load; played frames
carry their metrics; a frame typed in the frame box is reached without stopping at its
first digits; a plain click on the 3D ground acts on no data.

Each test drives one tab of Debian's Chromium (Playwright) on a drive written here.
"""

from __future__ import annotations

import io
from collections.abc import Iterator

import numpy as np
import pytest
from PIL import Image
from uihelpers import ARTIFACTS, app, browser, choose, geometric_tab, sessions_root, wait_for  # noqa: F401

from navviz.ui.panels import scene

pytestmark = pytest.mark.slow



def animation_frames(pg, n: int) -> None:  # noqa: ANN001
    """Wait for ``n`` of the tab's animation frames (the camera moves once per frame)."""
    pg.evaluate("n => new Promise(r => { const f = k => k ? requestAnimationFrame(() => f(k - 1)) : r(); f(n); })", n)


@pytest.fixture()
def tab(app, browser) -> Iterator[tuple]:  # noqa: ANN001, F811
    with geometric_tab(browser, app) as t:
        yield t


def canvas_point(pg) -> tuple[int, int]:  # noqa: ANN001
    """A point of the page where the 3D canvas is what the mouse reaches."""
    w, h = pg.viewport_size["width"], pg.viewport_size["height"]
    js = "([x, y]) => document.elementFromPoint(x, y)?.tagName === 'CANVAS'"
    cols = [x for x in range(0, w, 10) if pg.evaluate(js, [x, h // 2])]
    assert cols, "the 3D view is visible"
    return cols[len(cols) // 2], h // 2


def test_arrow_keys_step_the_frame_and_do_not_turn_the_camera(tab) -> None:  # noqa: ANN001
    """Issue 21, item 5: with the 3D view focused, → / ← step the timeline, and the camera
    (which viser turns with the arrow keys) stays put. W/A/S/D still fly it: holding A for
    as long afterwards moves it, so the camera's reports do reach the server."""
    pg, page = tab
    reports: list[np.ndarray] = []
    page.client.camera.on_update(lambda cam: reports.append(np.array(cam.position, float)))
    pg.mouse.click(*canvas_point(pg))  # focus the 3D view (a plain click acts on no data)
    assert page.refresher.wait_drawn(page.state.revision, 60)
    start = np.array(page.client.camera.position, float)
    frame0 = page.state.frame
    for key, want in (("ArrowRight", frame0 + 1), ("ArrowRight", frame0 + 2), ("ArrowLeft", frame0 + 1)):
        pg.keyboard.down(key)
        wait_for(lambda want=want: page.state.frame == want)
        animation_frames(pg, 20)  # held: viser's camera would turn on each of these frames
        pg.keyboard.up(key)
        assert page.refresher.wait_drawn(page.state.revision, 60)
    animation_frames(pg, 5)
    k = len(reports)  # every camera report sent while the arrows were held has arrived by ...
    pg.get_by_role("button", name="step ▶").click()  # ... this click's (one websocket, in order)
    wait_for(lambda: page.state.frame == frame0 + 2)
    moved = [float(np.linalg.norm(p - start)) for p in reports[:k]]
    assert max(moved, default=0.0) < 0.05, f"the arrow keys moved the camera by {max(moved):.2f} m"
    pg.mouse.click(*canvas_point(pg))
    pg.keyboard.down("KeyA")
    animation_frames(pg, 20)
    pg.keyboard.up("KeyA")
    wait_for(lambda: len(reports) > k and np.linalg.norm(reports[-1] - start) > 0.2)


def shot(pg) -> np.ndarray:  # noqa: ANN001
    return np.asarray(Image.open(io.BytesIO(pg.screenshot())).convert("RGB")).astype(int)


def hue_deg(rgb: np.ndarray) -> float:
    import colorsys

    return 360.0 * colorsys.rgb_to_hsv(*(np.asarray(rgb, float) / 255.0))[0]


def coloured_pixels(img: np.ndarray, box: tuple[slice, slice]) -> np.ndarray:
    """(n, 3) the pixels of ``box`` that have a colour (not white, grey or black)."""
    part = img[box]
    chroma = part.max(axis=2) - part.min(axis=2)
    return part[chroma > 40]


def test_polylines_show_their_colours_on_first_load(tab) -> None:  # noqa: ANN001
    """Issue 21, item 7: the route, the human's future and the planned path sometimes drew
    white-grey (per-point colours set after creation were lost on a page's first load).
    In a fresh tab, seen from above with everything else hidden (the ground map paints the
    route too), each line alone shows in its own colour. (The 3D lines are drawn with the
    cost map's relief on; by default they are painted on the ground.)"""
    pg, page = tab
    h = page.h.scene
    pg.get_by_text("3D view", exact=True).click()
    pg.get_by_label("Cost map relief", exact=True).check()
    wait_for(lambda: page.state.toggles.relief)
    assert page.refresher.wait_drawn(page.state.revision, 60)
    assert h.costmap is not None
    lines = {"future": (h.future, scene.FUTURE_RGB), "planned": (h.planned, scene.PLANNED_RGB),
             "route": (h.route, scene.ROUTE_RGB)}
    others = [h.costmap, h.laser, h.vehicle, h.ground]
    page.client.camera.up_direction = (0.0, 0.0, 1.0)
    page.client.camera.look_at = (6.0, 0.0, 0.0)
    x, y = canvas_point(pg)
    box = (slice(150, None), slice(x - 150, x + 150))  # the 3D view between the panels, below the notice
    for k, (name, (node, _)) in enumerate(lines.items()):
        for other in others + [n for n, _ in lines.values() if n is not node]:
            other.visible = False
        node.visible = True
        # the browser applies messages in order: once it reports this camera back, it has
        # applied the visibility changes sent before it
        want = (-4.0, 0.0, 14.0 + 0.5 * k)
        page.client.camera.position = want
        wait_for(lambda want=want: np.allclose(page.client.camera.position, want, atol=0.1))
        animation_frames(pg, 4)
        img = shot(pg)
        pg.screenshot(path=str(ARTIFACTS / f"ui_line_{name}.png"))
        px = coloured_pixels(img, box)
        assert len(px) > 300, f"the {name} line draws without colour ({len(px)} coloured pixels)"
        hue = hue_deg(np.median(px, axis=0))  # (drawn lighter than its sRGB value, but of its hue)
        nearest = min(lines, key=lambda n: abs((hue - hue_deg(lines[n][1]) + 180) % 360 - 180))
        assert nearest == name, f"the {name} line draws in hue {hue:.0f} deg, nearest to the {nearest} line's"
    for node in others + [n for n, _ in lines.values()]:
        node.visible = True


def test_playback_shows_metrics_of_the_frames_it_plays(tab) -> None:  # noqa: ANN001
    """Issue 21, item 10: during playback (not recording) no weak label was computed, so
    IOU / cover_rate read "-" on every played frame. Now the label worker works a few
    frames ahead of playback: frames drawn while playing carry their metrics."""
    pg, page = tab
    drawn: list[tuple[int, float]] = []
    real = page._push

    def spy(state, res, problem) -> None:  # noqa: ANN001 - observes the real redraw, which still runs
        if res is not None and state.playing:
            drawn.append((res.frame, res.metrics.get("iou", float("nan"))))
        real(state, res, problem)

    page._push = spy  # type: ignore[method-assign]
    start = page.state.frame
    choose(pg, "Speed", "0.5x")
    pg.get_by_role("button", name="Play").click()
    wait_for(lambda: len({f for f, iou in drawn if np.isfinite(iou) and f > start + 1}) >= 3)
    pg.get_by_role("button", name="Pause").click()
    wait_for(lambda: not page.state.playing)
    page._push = real  # type: ignore[method-assign]
    played = {f for f, _ in drawn}
    assert page.labels is not None
    assert sum(page.labels.has(f) for f in played) >= 3, "labels of frames only played through were computed"


def test_a_frame_typed_in_the_box_is_reached_without_its_first_digits(tab) -> None:  # noqa: ANN001
    """Issue 21, low: typing 25 in the frame box beside the timeline's slider jumped to
    frame 2, then 25 (the box sends every keystroke). The page goes to 25 only."""
    pg, page = tab
    drawn: list[int] = []
    real = page._push

    def spy(state, res, problem) -> None:  # noqa: ANN001 - observes the real redraw, which still runs
        drawn.append(state.frame)
        real(state, res, problem)

    page._push = spy  # type: ignore[method-assign]
    assert page.h.timeline.typed is not None
    page.h.timeline.typed.wait_s = 600.0  # only the digits decide (a loaded machine may space the keystrokes out)
    box = pg.locator("[role=slider]").first.locator(
        "xpath=ancestor::div[.//input[not(@type='hidden')]][1]//input[not(@type='hidden')]").first
    box.click()
    box.press("Control+a")
    box.press_sequentially("25", delay=150)
    wait_for(lambda: page.state.frame == 25)
    assert page.refresher.wait_drawn(page.state.revision, 60)
    page._push = real  # type: ignore[method-assign]
    assert 2 not in drawn, drawn
    assert box.input_value() == "25"


def test_a_plain_click_on_the_ground_orbits_and_a_shift_click_selects(tab) -> None:  # noqa: ANN001
    """Issue 21, item 4: any short click on the 3D ground while orbiting acted on the data
    (the frame jumped; in pin mode a click made a pin). A plain click now reaches the
    server and changes nothing; a shift+click selects the frame nearest the point."""
    pg, page = tab
    seen: list[bool] = []
    page.h.scene.ground.on_click(lambda _: seen.append(False))
    page.h.scene.ground.on_click(modifier="shift")(lambda _: seen.append(True))
    frame0, pins0 = page.state.frame, page.state.edit.pins
    x, y = canvas_point(pg)
    y = int(y * 1.3)  # below the middle: the ground ahead of the car
    for mode in ("select frame", "pin route point"):
        choose(pg, "Shift+click on 3D map", mode)
        wait_for(lambda mode=mode: page.state.click_mode == mode)
        n = len(seen)
        pg.mouse.click(x, y)
        wait_for(lambda n=n: len(seen) > n)
        assert page.refresher.wait_drawn(page.state.revision, 60)
        assert (page.state.frame, page.state.edit.pins) == (frame0, pins0), f"a plain click acted ({mode})"
    choose(pg, "Shift+click on 3D map", "select frame")
    wait_for(lambda: page.state.click_mode == "select frame")
    pg.keyboard.down("Shift")
    pg.mouse.click(x, y)
    pg.keyboard.up("Shift")
    wait_for(lambda: True in seen and page.state.frame != frame0)
    assert page.state.edit.pins == pins0
