"""The web tool in a real browser (Debian's Chromium through Playwright).

One tab is shared by the tests, which run in file order (each new tab costs seconds of
shader compiling in software WebGL); the two-tab test opens a second one.
"""

from __future__ import annotations

import io
import time
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest
from PIL import Image
from uihelpers import (  # noqa: F401
    ARTIFACTS,
    HoldingRelay,
    app,
    browser,
    choose,
    open_page,
    sessions_root,
    wait_for,
    wait_for_new_page,
    wait_idle,
)

from navviz.ui.panels.views import instruction_view

pytestmark = pytest.mark.slow




def shot(locator) -> np.ndarray:  # noqa: ANN001
    return np.asarray(Image.open(io.BytesIO(locator.screenshot())).convert("RGB")).astype(np.int16)


def image_of_size(pg, w: int, h: int):  # noqa: ANN001, ANN201
    """The page's image of natural size ``w`` x ``h``."""
    js = f"() => [...document.images].findIndex(i => i.naturalWidth === {w} && i.naturalHeight === {h})"
    wait_for(lambda: pg.evaluate(js) >= 0)
    return pg.locator("img").nth(pg.evaluate(js))


def camera_img(pg):  # noqa: ANN001, ANN201
    """The camera view: the page's image of the camera's size (648 x 314)."""
    return image_of_size(pg, 648, 314)


def settle(pg, page) -> None:  # noqa: ANN001
    """The server drew the newest state and the browser painted it."""
    wait_idle(page)
    time.sleep(0.5)
    pg.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")


@pytest.fixture(scope="module")
def tab(app, browser):  # noqa: ANN001, ANN201, F811
    pg, page = open_page(browser, app)
    # the tests check the page's mechanics with the geometric baseline (no network): its path
    # is the drawn route placed with the erroneous pose, so it moves with a GPS offset
    choose(pg, "Model variant", "geometric")
    wait_for(lambda: page.state.probe.variant == "geometric")
    wait_idle(page)
    yield pg, page
    pg.close()


def test_page_connects_and_shows_views(tab) -> None:  # noqa: ANN001
    pg, page = tab

    def shown() -> int:  # images decoded at their real size (not the 8x8 placeholders)
        return pg.evaluate("() => [...document.images].filter(i => i.naturalWidth > 64).length")

    wait_for(lambda: shown() >= 3)  # camera, instruction, map
    assert page.last_result is not None and page.last_result.frame == 0
    assert pg.get_by_text("frame 0", exact=False).count() >= 1
    settle(pg, page)
    ARTIFACTS.mkdir(exist_ok=True)
    pg.screenshot(path=str(ARTIFACTS / "ui_main.png"))
    # the camera view shows the predicted path: a green tint over the random camera image
    img = shot(camera_img(pg))
    green = (img[..., 1] > img[..., 0] + 40) & (img[..., 1] > img[..., 2] + 40)
    assert green.mean() > 0.02


def test_timeline_step_moves_the_frame(tab) -> None:  # noqa: ANN001
    pg, page = tab
    pg.get_by_role("button", name="step ▶").click()
    wait_for(lambda: page.state.frame == 1)
    wait_idle(page)
    assert page.last_result.frame == 1
    pg.get_by_text("frame 1", exact=False).first.wait_for()
    pg.get_by_role("button", name="◀ step").click()
    wait_for(lambda: page.state.frame == 0)


def test_turn_left_changes_the_instruction_and_an_offset_reaches_the_model(tab) -> None:  # noqa: ANN001
    pg, page = tab
    settle(pg, page)
    before = page.last_result
    choose(pg, "Instruction", "turn left")
    wait_for(lambda: page.state.probe.source == "left")
    settle(pg, page)
    assert page.last_result.sources[0] == "left"
    assert not np.array_equal(page.last_result.instructions[0], before.instructions[0]), "the fake instruction"
    choose(pg, "Instruction", "aligned route")
    wait_for(lambda: page.state.probe.source == "route")
    settle(pg, page)
    route = page.last_result
    shape = instruction_view(page.state.ctx, route, page.state.probe.heading_deg).shape
    before_src = image_of_size(pg, shape[1], shape[0]).get_attribute("src")
    pg.get_by_role("button", name="hard").click()  # a GPS error of about 4 m in a random direction
    wait_for(lambda: page.state.probe.lateral_m != 0.0 or page.state.probe.longitudinal_m != 0.0)
    settle(pg, page)
    after = page.last_result
    # (how far the path moves depends on the drawn direction and on the model: rand_navi is
    # trained to keep its path under such errors; what must hold is that the error reached it)
    assert not np.array_equal(after.instructions[0], route.instructions[0]), "the offset moved the instruction crop"
    assert not np.array_equal(after.path_probs[0], route.path_probs[0]), "the path was predicted from the offset crop"
    # the page was sent the new instruction view (a new image; how different it looks depends on
    # the drawn direction: along the road the crop barely changes)
    wait_for(lambda: image_of_size(pg, shape[1], shape[0]).get_attribute("src") != before_src)
    pg.screenshot(path=str(ARTIFACTS / "ui_offset.png"))
    pg.get_by_role("button", name="none").click()
    wait_for(lambda: page.state.probe.lateral_m == 0.0 and page.state.probe.longitudinal_m == 0.0)


def test_compare_mode_shows_three_fakes(tab) -> None:  # noqa: ANN001
    pg, page = tab
    pg.get_by_label("Compare straight / left / right", exact=True).check()
    wait_for(lambda: page.state.probe.compare)
    settle(pg, page)
    res = page.last_result
    assert res.sources[0] == "route" and set(res.sources[1:]) == {"straight", "left", "right"}
    assert len(res.path_probs) == 4 and page.h.views.compare.visible
    left, right = res.instructions[res.sources.index("left")], res.instructions[res.sources.index("right")]
    assert not np.array_equal(left, right), "the fakes are different instructions"
    pg.screenshot(path=str(ARTIFACTS / "ui_compare.png"))
    pg.get_by_label("Compare straight / left / right", exact=True).uncheck()
    wait_for(lambda: not page.state.probe.compare)


def test_playback_then_pause_shows_the_current_frame(tab) -> None:  # noqa: ANN001
    """Playback computes the next frame ahead and resends only what changed; once paused,
    every view is the paused frame's (and its weak label comes back)."""
    pg, page = tab
    choose(pg, "Speed", "8x")
    wait_for(lambda: page.state.speed == 8.0)
    pg.get_by_role("button", name="Play").click()
    wait_for(lambda: page.state.frame >= 6)
    pg.get_by_role("button", name="Pause").click()
    wait_for(lambda: not page.state.playing)
    page.labels.compute_now(page.state.frame)
    page.state.set()
    settle(pg, page)
    res, frame = page.last_result, page.state.frame
    assert res.frame == frame and res.real_mask is not None
    s = page.state.ctx.session
    assert np.array_equal(res.image, s.image(frame))
    assert np.array_equal(res.scan.points_vehicle_m, s.laser(frame).points_vehicle_m)
    pg.get_by_text(f"frame {frame}", exact=False).first.wait_for()
    from navviz.ui import render
    from navviz.ui.panels.scene import thin_laser

    want = render.camera_overlay(res.image, res.path_probs[0], s.manifest.calibration, page.state.toggles,
                                 res.real_mask, res.scan)
    assert np.array_equal(page.h.views.camera.image, want), "the camera view is the paused frame's"
    keep = thin_laser(res.scan.points_vehicle_m)
    assert np.array_equal(page.h.scene.laser.points, res.scan.points_vehicle_m[keep].astype(np.float16))
    choose(pg, "Speed", "1x")
    for _ in range(frame):  # back to frame 0 for the tests below
        page.state.step(-1)
    wait_for(lambda: page.state.frame == 0)
    wait_idle(page)


def test_record_toggle_writes_an_rrd(tab, sessions_root) -> None:  # noqa: ANN001, F811
    from navviz.log.readback import read_rrd

    pg, page = tab
    folder = sessions_root / "drive" / "recordings"
    before = set(folder.glob("*.rrd")) if folder.is_dir() else set()
    pg.get_by_label("Record to .rrd", exact=True).check(force=True)
    wait_for(lambda: page.h.record.recorder is not None)
    pg.get_by_role("button", name="step ▶").click()
    wait_for(lambda: page.state.frame == 1)
    wait_idle(page)
    pg.get_by_label("Record to .rrd", exact=True).uncheck(force=True)
    wait_for(lambda: page.h.record.recorder is None and page.h.record.last_path is not None)
    new = set(folder.glob("*.rrd")) - before
    assert len(new) == 1
    summary = read_rrd(new.pop())
    assert summary.recordings == 1 and len(summary.entities) > 3
    pg.get_by_role("button", name="◀ step").click()
    wait_for(lambda: page.state.frame == 0)


def test_broken_session_shows_error_and_server_keeps_running(tab) -> None:  # noqa: ANN001
    pg, page = tab
    choose(pg, "Drive", "broken (broken)")
    wait_for(lambda: page.state.error is not None)
    pg.get_by_text("Cannot open this session", exact=False).first.wait_for()
    assert "manifest.json" in page.state.error
    choose(pg, "Drive", next(lab for lab in page.h.sessions.by_label if lab.startswith("drive")))
    wait_for(lambda: page.state.error is None and page.state.ctx is not None)
    wait_idle(page)
    assert page.last_result is not None


def test_pin_workflow_writes_the_alignment_file(tab, sessions_root) -> None:  # noqa: ANN001, F811
    from navviz.route import read_alignment

    pg, page = tab
    folder = sessions_root / "drive"
    for k in range(1, 4):
        pg.get_by_role("button", name="step ▶").click()
        wait_for(lambda k=k: page.state.frame == k)
    wait_idle(page)
    aligned = int(page.state.ctx.alignment.route_index[3])
    target = aligned + 3
    box = pg.get_by_label("Route point", exact=True)
    # the browser shows frame 3's route point before we type: the crossing of that push and
    # a typed value is its own test (below); here the typed value must simply land
    wait_for(lambda: box.input_value() == str(aligned))
    box.fill(str(target))
    box.press("Enter")
    wait_for(lambda: page.state.selected_route_index == target)
    pg.get_by_role("button", name="Pin frame → route point").click()
    wait_for(lambda: any(p.frame == 3 and p.route_index == target for p in page.state.edit.pins))
    pg.get_by_text("frames moved", exact=False).first.wait_for()
    pg.get_by_role("button", name="Save alignment").click()
    wait_for(lambda: not page.state.edit.dirty)
    saved, rev = read_alignment(folder)
    assert rev == page.state.ctx.revision
    assert any(p.frame == 3 and p.route_index == target for p in saved.pins)
    assert saved.route_index[3] == target


def test_two_tabs_consistent_state_and_save_conflict(tab, app, browser, sessions_root) -> None:  # noqa: ANN001, F811
    """Tab A (the shared one, holding the pin saved above) removes it; tab B, opened now,
    pins frame 0. A saves first; B's save must report the conflict, and after B reloads
    both tabs hold the same alignment."""
    from navviz.route import read_alignment

    pg_a, a = tab
    pg_b, b = open_page(browser, app)
    assert a.state.ctx.revision == b.state.ctx.revision, "both tabs hold the saved alignment"
    assert a.state.ctx.alignment.pins == b.state.ctx.alignment.pins and a.state.ctx.alignment.pins
    pg_a.get_by_role("button", name="Remove pin at frame").click()
    wait_for(lambda: a.state.edit.dirty and not a.state.edit.pins)
    pg_b.get_by_role("button", name="Pin frame → route point").click()
    wait_for(lambda: b.state.edit.dirty and any(p.frame == 0 for p in b.state.edit.pins))
    pg_a.get_by_role("button", name="Save alignment").click()
    wait_for(lambda: not a.state.edit.dirty)
    saved_a, rev_a = read_alignment(sessions_root / "drive")
    assert not saved_a.pins
    pg_b.get_by_role("button", name="Save alignment").click()
    pg_b.get_by_text("Not saved", exact=True).first.wait_for()
    assert "conflict" in b.state.edit.message.lower() and b.state.edit.dirty
    saved, rev = read_alignment(sessions_root / "drive")
    assert rev == rev_a and saved.pins == saved_a.pins, "tab A's save was not overwritten"
    pg_b.screenshot(path=str(ARTIFACTS / "ui_conflict.png"))
    pg_b.get_by_role("button", name="Reload saved").click()
    wait_for(lambda: b.state.ctx.revision == rev_a)
    assert b.state.ctx.alignment.pins == a.state.ctx.alignment.pins == saved.pins
    assert np.array_equal(b.state.ctx.alignment.route_index, a.state.ctx.alignment.route_index)
    wait_idle(b)  # closing mid-draw would leave the draw pushing to a closed connection (viser warns)
    pg_b.close()


@contextmanager
def relayed_tab(app, browser) -> Iterator[tuple]:  # noqa: ANN001, F811
    """A new tab that reaches the app through a ``HoldingRelay``: (playwright page, server Page, relay)."""
    relay = HoldingRelay(app.server.get_port())
    with app.lock:
        before = set(app.pages)
    pg = browser.new_page(viewport={"width": 1280, "height": 800})
    pg.set_default_timeout(120_000)
    try:
        pg.goto(f"http://127.0.0.1:{relay.port}")
        page = wait_for_new_page(app, before)
        assert page.refresher.wait_drawn(1, timeout_s=60)
        yield pg, page, relay
        wait_idle(page)
    finally:
        pg.close()
        relay.close()


def test_route_point_edit_survives_a_crossing_redraw(app, browser) -> None:  # noqa: ANN001, F811
    """The race of a typed route point and a redraw: the redraw of a new frame pushes that
    frame's route point to the box while the user's typed one is still on its way to the
    server (held in a relay between browser and server, to make the crossing certain). The
    box must end showing the typed value, which is the one a pin uses."""
    with relayed_tab(app, browser) as (pg, page, relay):
        box = pg.get_by_label("Route point", exact=True)
        route_index = page.state.ctx.alignment.route_index
        aligned0 = int(route_index[0])
        wait_for(lambda: box.input_value() == str(aligned0))
        typed = aligned0 + 5
        frame = next(k for k in range(1, len(route_index)) if int(route_index[k]) not in (aligned0, typed))
        stale = int(route_index[frame])

        relay.hold()  # from now on what the browser sends waits in the relay
        box.fill(str(typed))
        box.press("Enter")
        wait_for(lambda: relay.held_bytes() > 0)
        time.sleep(0.3)
        assert page.state.selected_route_index is None, "the typed value is held, the server has not seen it"
        page.state.set(frame=frame)  # the redraw pushes the new frame's route point ...
        wait_for(lambda: box.input_value() == str(stale))  # ... and the browser shows it: the crossing
        relay.release()  # now the typed value reaches the server
        wait_for(lambda: page.state.selected_route_index == typed)
        wait_idle(page)
        wait_for(lambda: box.input_value() == str(typed), timeout_s=10)


def frame_slider(pg):  # noqa: ANN001, ANN201
    """The thumb of the timeline's frame slider (the page's first slider)."""
    return pg.locator("[role=slider]").first


def frame_slider_value(pg) -> int:  # noqa: ANN001
    """The frame the timeline's slider shows (its thumb's aria-valuenow)."""
    return int(frame_slider(pg).get_attribute("aria-valuenow"))


def test_frame_typed_during_playback_survives_the_crossing(app, browser) -> None:  # noqa: ANN001, F811
    """The same race for the frame box beside the timeline's slider: the user types a frame
    during playback, and playback's pushes of the next frames cross it (the relay holds the
    typed one until the browser has shown such a push). The typed frame must pause playback
    on it, and the slider and the box must then show the frame the server holds. The crossing
    is read on the slider: the box does not take pushes while it has the focus."""
    with relayed_tab(app, browser) as (pg, page, relay):
        slider = page.h.timeline.slider
        edits: list[int] = []  # what the browser sent, as the server received it
        slider.on_update(lambda e: edits.append(int(slider.value)) if e.client is not None else None)
        box = frame_slider(pg).locator("xpath=ancestor::div[.//input[not(@type='hidden')]][1]"
                                       "//input[not(@type='hidden')]").first  # the number box beside it
        wait_for(lambda: frame_slider_value(pg) == 0)
        typed = 1
        relay.hold()
        time.sleep(0.3)  # what the browser sent before the hold (its echo of the first push of the
        wait_idle(page)  # slider, once seen in CI) reaches the server now, and is not this test's edit
        edits.clear()
        box.fill(str(typed))
        box.press("Enter")
        wait_for(lambda: relay.held_bytes() > 0)
        page.state.set(speed=0.5, playing=True)  # 5 frames/s: the next frames' pushes ...
        wait_for(lambda: frame_slider_value(pg) >= 2)  # ... reach the browser after the typed frame left it
        assert page.state.playing and not edits, ("the typed frame is held, the server has not seen it",
                                                  page.state.playing, edits)
        relay.release()
        wait_for(lambda: edits and not page.state.playing)
        assert edits[0] == typed, "the typed frame reached the server first and paused playback"
        # a frame that could still grow by a digit (1 of 40) waits for the next keystroke
        # (timeline.TypedFrame): the server holds the last edit once none is waiting
        wait_for(lambda: page.h.timeline.typed.waiting() is None and page.state.frame == edits[-1])
        wait_idle(page)
        held = page.state.frame
        # the box may send a pushed frame back as an edit of its own (the browser's number box,
        # not navviz); then the server holds that one, and the page must show it all the same
        assert held == edits[-1], (held, edits)
        wait_for(lambda: frame_slider_value(pg) == held, timeout_s=10)
        box.blur()
        wait_for(lambda: box.input_value() == str(page.state.frame), timeout_s=10)
        assert page.state.frame == frame_slider_value(pg) and not page.state.playing
