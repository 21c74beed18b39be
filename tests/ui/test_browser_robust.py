"""The web tool in a real browser, where it used to go wrong (issues 21 and 22): a redraw
that raised froze the tab for good, the 3D ground map was mirrored, a typed route point
stuck to later pins, and values sent by the browser were trusted.

Each test drives one tab of Debian's Chromium (Playwright) on sessions written here.
"""

from __future__ import annotations

import io
from collections.abc import Iterator
from pathlib import Path

import msgspec
import numpy as np
import pytest
from factories import tiny_calibration, write_tiny_session
from PIL import Image
from uihelpers import ARTIFACTS, browser, choose, free_port, open_page, wait_for, wait_for_new_page, wait_idle  # noqa: F401

from navviz.ui.app import App, build_app

pytestmark = pytest.mark.slow
GREEN, MAGENTA = (0, 160, 0), (200, 0, 200)




def edge_point_vehicle_m(h: int = 314, w: int = 648) -> np.ndarray:
    """(1, 3) a laser return that projects to column w - 0.4 (rounds to w: outside the image)."""
    cal = tiny_calibration(h, w)
    z = 10.0
    x = (w - 0.4 - cal.K[0, 2]) * z / cal.K[0, 0]
    p_cam = np.array([x, 0.0, z, 1.0])
    return (cal.T_vehicle_camera @ p_cam)[None, :3]


@pytest.fixture(scope="module")
def root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """"drive": the map green north of y = 0 and magenta south of it (left / right of a car
    driving east), a laser return at the image's right edge in every scan; "dirframe": the
    same drive whose camera frame 5 is a directory; "broken": a manifest that is not JSON."""
    root = tmp_path_factory.mktemp("sessions")
    map_rgb = np.zeros((80, 160, 3), np.uint8)
    map_rgb[:40], map_rgb[40:] = GREEN, MAGENTA  # row 40 is y = 0 (0.5 m/px, y from 20 m down)
    for name in ("drive", "dirframe"):
        write_tiny_session(root / name, frames=40, h=314, w=648, map_rgb=map_rgb,
                           extra_points_vehicle_m=edge_point_vehicle_m())
    (root / "broken").mkdir()
    (root / "broken" / "manifest.json").write_text("{ not json")
    jpg = root / "dirframe" / "camera" / "000005.jpg"
    jpg.unlink()
    jpg.mkdir()
    return root


@pytest.fixture(scope="module")
def app(root: Path) -> Iterator[App]:
    a = build_app(root, "drive", port=free_port())
    yield a
    a.stop()


@pytest.fixture()
def tab(app, browser):  # noqa: ANN001, ANN201, F811
    pg, page = open_page(browser, app)
    choose(pg, "Model variant", "geometric")
    wait_for(lambda: page.state.probe.variant == "geometric")
    wait_idle(page)
    yield pg, page
    wait_idle(page)
    pg.close()


def step(pg, page, to: int) -> None:  # noqa: ANN001
    """Click the step buttons until the page is at frame ``to``."""
    while page.state.frame != to:
        k = page.state.frame
        pg.get_by_role("button", name="step ▶" if to > k else "◀ step").click()
        wait_for(lambda k=k: page.state.frame != k)
    wait_idle(page)


def test_laser_overlay_at_the_image_edge_draws_and_the_tab_keeps_working(tab) -> None:  # noqa: ANN001
    """Issue 21, High 1: ticking "Laser points projected" with a return that rounds to
    column 648 raised in the redraw thread, and the tab froze."""
    pg, page = tab
    pg.get_by_text("Overlays", exact=True).click()
    pg.get_by_label("Laser points projected", exact=True).check()
    wait_for(lambda: page.state.toggles.laser)
    wait_idle(page)
    assert page.problem is None and page.last_result is not None
    assert page.h.views.camera.image is not None
    step(pg, page, 2)  # the tab still draws: steps land
    assert page.last_result.frame == 2 and page.problem is None
    pg.get_by_text("frame 2", exact=False).first.wait_for()
    pg.get_by_label("Laser points projected", exact=True).uncheck()
    wait_for(lambda: not page.state.toggles.laser)


def test_a_frame_that_cannot_be_read_is_shown_and_the_tab_keeps_working(tab) -> None:  # noqa: ANN001
    """Issue 22, 1: a camera frame that is a directory raised an OSError in the redraw; the
    page must say so and draw the next frame when asked."""
    pg, page = tab
    choose(pg, "Drive", next(lab for lab in page.h.sessions.by_label if lab.startswith("dirframe")))
    wait_for(lambda: page.state.session_name == "dirframe" and page.state.ctx is not None)
    step(pg, page, 5)
    assert page.problem is not None and "frame 5" in page.problem
    pg.get_by_text("frame 5 could not be drawn", exact=False).first.wait_for()
    pg.screenshot(path=str(ARTIFACTS / "ui_frame_error.png"))
    step(pg, page, 6)
    assert page.problem is None and page.last_result.frame == 6
    wait_for(lambda: pg.get_by_text("could not be drawn", exact=False).count() == 0)


def gui_update(handle, value) -> bytes:  # noqa: ANN001
    """What a browser sends when it changes a widget: viser's GuiUpdateMessage, msgpack."""
    return msgspec.msgpack.encode({"type": "GuiUpdateMessage", "uuid": handle._impl.uuid, "updates": {"value": value}})


def test_values_sent_by_the_browser_are_clamped(tab, app) -> None:  # noqa: ANN001, F811
    """Issue 22, 1: the server took any value a websocket sent (frame -1 or 999999, a route
    point past the route, a speed or instruction not offered, a NaN offset): each is clamped
    or refused, and the page keeps drawing. The messages come from a websocket that a script
    in the tab opens to the app, as a hostile page would (viser's own socket lives in a
    worker, out of the test's reach)."""
    import viser

    pg, _ = tab
    with app.lock:
        before = set(app.pages)
    pg.evaluate("""async ([url, proto]) => {
        const ws = new WebSocket(url, [proto]);
        ws.binaryType = "arraybuffer";
        await new Promise((ok, fail) => { ws.onopen = ok; ws.onerror = fail; });
        window.__hostile = ws;
    }""", [f"ws://127.0.0.1:{app.server.get_port()}", f"viser-v{viser.__version__}"])

    def send(data: bytes) -> None:
        pg.evaluate("(b) => window.__hostile.send(new Uint8Array(b))", list(data))

    # viser counts a client as connected once it has told its camera
    send(msgspec.msgpack.encode({"type": "ViewerCameraMessage", "wxyz": (1.0, 0.0, 0.0, 0.0),
                                 "position": (0.0, 0.0, 10.0), "fov": 1.0, "near": 0.1, "far": 1000.0,
                                 "image_height": 600, "image_width": 800, "look_at": (0.0, 0.0, 0.0),
                                 "up_direction": (0.0, 0.0, 1.0)}))
    page = wait_for_new_page(app, before)
    assert page.refresher.wait_drawn(1, timeout_s=60)

    n, h = page.state.ctx.session.num_frames, page.h
    for value, want in ((999999, n - 1), (-1, 0), (7, 7)):
        send(gui_update(h.timeline.slider, value))
        wait_for(lambda want=want: page.state.frame == want)
        wait_idle(page)
        assert page.problem is None and page.last_result.frame == want
        assert h.timeline.slider.value == want, "the widget shows what the server holds"
    send(gui_update(h.editor.route_index, 10**9))
    wait_for(lambda: page.state.selected_route_index is not None)
    assert page.state.selected_route_index == len(page.state.ctx.rp.xy_m) - 1
    for handle, value in ((h.timeline.speed, "1e9x"), (h.probing.source, "backwards"),
                          (h.probing.variant, "nonexistent"), (h.editor.click_mode, "delete everything")):
        rev = page.state.revision
        send(gui_update(handle, value))
        wait_for(lambda rev=rev: page.state.revision > rev)
    send(gui_update(h.probing.lateral, float("nan")))
    send(gui_update(h.probing.heading, 1e6))
    wait_for(lambda: page.state.probe.heading_deg == 90.0)
    wait_idle(page)
    st = page.state
    assert st.speed == 1.0 and st.probe.source == "route" and st.probe.variant in app.predictors.names()
    assert st.click_mode == "select frame" and st.probe.lateral_m == 0.0
    assert h.timeline.speed.value == "1x" and h.probing.source.value == "aligned route"
    assert page.problem is None and page.refresher.failures == 0
    send(gui_update(h.timeline.slider, 8))  # and the page still follows what is sent
    wait_for(lambda: page.state.frame == 8)
    wait_idle(page)
    assert page.last_result.frame == 8
    pg.evaluate("() => window.__hostile.close()")


def shot(pg) -> np.ndarray:  # noqa: ANN001
    return np.asarray(Image.open(io.BytesIO(pg.screenshot())).convert("RGB")).astype(np.int16)


def test_the_ground_map_is_not_mirrored(tab) -> None:  # noqa: ANN001
    """Issue 21, High 2: the 3D ground map showed the vehicle's left on its right, so a
    click acted on another place than the one under the cursor. Here the map is green left
    of the drive and magenta right of it; the browser's own click ray says where a pixel is
    on the ground, and the pixel's colour must be the map's there."""
    pg, page = tab
    clicks: list[tuple[float, float]] = []

    @page.h.scene.ground.on_click
    def _(event) -> None:  # noqa: ANN001
        o, d = np.asarray(event.ray_origin), np.asarray(event.ray_direction)
        t = (-0.05 - o[2]) / d[2]
        clicks.append((float(o[0] + t * d[0]), float(o[1] + t * d[1])))

    page.client.camera.up_direction = (0.0, 0.0, 1.0)
    page.client.camera.position = (-30.0, 0.0, 45.0)  # high behind the car: the sides of the road in view
    page.client.camera.look_at = (-12.0, 0.0, 0.0)
    wait_for(lambda: np.allclose(page.client.camera.position, (-30.0, 0.0, 45.0), atol=0.5))
    pg.evaluate("() => new Promise(r => setTimeout(() => requestAnimationFrame(() => requestAnimationFrame(r)), 500))")
    img = shot(pg)
    pg.screenshot(path=str(ARTIFACTS / "ui_ground.png"))
    # the 3D view between the panels: the columns where the canvas is what a click reaches
    js = "([x, y]) => document.elementFromPoint(x, y)?.tagName === 'CANVAS'"
    w, hgt = pg.viewport_size["width"], pg.viewport_size["height"]
    cols = [x for x in range(0, w, 10) if pg.evaluate(js, [x, hgt // 2])]
    assert len(cols) > 10, "the 3D view is visible"
    seen = []
    for y in (int(0.25 * hgt), int(0.75 * hgt)):
        for x in (cols[2], cols[-3]):
            n = len(clicks)
            pg.mouse.click(x, y)
            wait_for(lambda n=n: len(clicks) > n)
            xy = clicks[-1]
            if not 3.0 < abs(xy[1]) < 18.0 or not -18 < xy[0] < 38:  # on the drive's line or off the map
                continue
            patch = np.median(img[y - 3:y + 4, x - 3:x + 4].reshape(-1, 3), axis=0)
            want = GREEN if xy[1] > 0 else MAGENTA
            other = MAGENTA if xy[1] > 0 else GREEN
            assert np.abs(patch - want).sum() < np.abs(patch - other).sum(), (xy, patch.tolist(), (x, y))
            seen.append(xy[1] > 0)
    assert True in seen and False in seen, "clicked both sides of the drive"
    wait_idle(page)


def test_a_typed_route_point_belongs_to_its_frame(tab) -> None:  # noqa: ANN001
    """Issue 21, High 3: a route point typed at one frame was used by later pins and breaks
    on other frames (type, pin, undo; step; "Break here" broke to the typed point)."""
    pg, page = tab
    step(pg, page, 3)
    ctx = page.state.ctx
    aligned3 = int(ctx.alignment.route_index[3])
    typed = aligned3 + 4
    box = pg.get_by_label("Route point", exact=True)
    wait_for(lambda: box.input_value() == str(aligned3))
    box.fill(str(typed))
    box.press("Enter")
    wait_for(lambda: page.state.selected_route_index == typed)
    pg.get_by_role("button", name="Pin frame → route point").click()
    wait_for(lambda: any(p.frame == 3 and p.route_index == typed for p in page.state.edit.pins))
    pg.get_by_role("button", name="Undo", exact=True).click()
    wait_for(lambda: not page.state.edit.pins)
    step(pg, page, 6)
    aligned6 = int(page.state.ctx.alignment.route_index[6])
    assert aligned6 != typed
    wait_for(lambda: box.input_value() == str(aligned6))
    pg.get_by_role("button", name="Break here (revisit)").click()
    wait_for(lambda: any(p.frame == 6 for p in page.state.edit.pins))
    brk = next(p for p in page.state.edit.pins if p.frame == 6)
    assert brk.route_index == aligned6 and brk.kind == "break", (brk, aligned6, typed)
    pg.get_by_role("button", name="Undo", exact=True).click()
    wait_for(lambda: not page.state.edit.pins)


def test_a_broken_session_clears_the_previous_drive_and_record_says_why(tab) -> None:  # noqa: ANN001
    """Issue 21, Medium 8: choosing a broken session kept the previous drive's views and
    slider range, and Record then did nothing and said nothing."""
    pg, page = tab
    camera = "() => [...document.images].filter(i => i.naturalWidth === 648 && i.naturalHeight === 314).length"
    wait_for(lambda: pg.evaluate(camera) >= 1)
    choose(pg, "Drive", "broken (broken)")
    wait_for(lambda: page.state.error is not None)
    wait_idle(page)
    pg.get_by_text("Cannot open this session", exact=False).first.wait_for()
    wait_for(lambda: pg.evaluate(camera) == 0)  # the old drive's camera view is gone from the page
    assert page.h.timeline.slider.disabled and page.h.timeline.slider.max == 1
    assert len(page.h.scene.laser.points) <= 1
    # (a click, not check(): the server unticks it at once, before check() could see it ticked)
    pg.get_by_label("Record to .rrd", exact=True).click(force=True)
    pg.get_by_text("Nothing to record", exact=False).first.wait_for()
    wait_for(lambda: not page.state.recording)
    assert page.h.record.recorder is None
    wait_for(lambda: not pg.get_by_label("Record to .rrd", exact=True).is_checked())
    pg.screenshot(path=str(ARTIFACTS / "ui_broken_session.png"))


def test_study_tab_junctions_scan_plot_and_downloads(tab, root) -> None:  # noqa: ANN001
    """Issue 21, what a researcher misses: the junctions and the model's worst / missed
    frames a click away, the metrics over the drive with the current frame marked, and
    downloads of the alignment and the route."""
    import json

    pg, page = tab
    (root / "drive" / "truth").mkdir(exist_ok=True)
    (root / "drive" / "truth" / "junctions.json").write_text(json.dumps(
        [{"frame": 12, "options": ["straight", "left"], "taken": "left"}]))
    page._junctions = (None, [])  # (the drive was opened before the file existed)
    pg.get_by_role("tab", name="Study").click()
    page.state.set()
    wait_idle(page)
    choose(pg, "Junction", "frame 12 · left 90° · truth")
    wait_for(lambda: page.state.frame == 12)
    wait_idle(page)
    pg.get_by_role("button", name="Scan the drive (current probe)").click()
    wait_for(lambda: page.h.study.scanner is not None and page.h.study.scanner.done == len(page.h.study.scanner.frames),
             timeout_s=300)
    page.state.set()
    wait_idle(page)
    scan = page.h.study.scanner.result()
    # IOU is NaN exactly where the weak label is empty (docs/evaluation.md), as in the page
    from navviz.labels import weak_label

    labelled = np.array([weak_label(page.state.ctx.session, int(f)).path_mask.any() for f in scan.frames])
    assert len(scan.frames) == 40 and labelled.sum() > 5
    assert np.array_equal(np.isfinite(scan.metrics["iou"]), labelled)
    worst_frame, worst_iou = scan.worst(1)[0]
    assert worst_iou == np.nanmin(scan.metrics["iou"])
    label = next(lab for lab, f in page.h.study.by_label["worst"].items() if f == worst_frame)
    choose(pg, "Worst IOU", label)
    wait_for(lambda: page.state.frame == worst_frame)
    wait_idle(page)
    x, iou, cover, mark = page.h.study.plot.data
    at = np.flatnonzero(np.isfinite(mark))
    assert set(x[at]) == {float(worst_frame)} and sorted(mark[at]) == [0.0, 100.0], "the plot marks this frame"
    assert np.nanmax(iou) <= 100.0 and np.isfinite(iou).sum() == labelled.sum()
    pg.locator(".uplot").first.wait_for()
    pg.screenshot(path=str(ARTIFACTS / "ui_study.png"))
    with pg.expect_download() as dl:
        pg.get_by_role("button", name="alignment.json").click()
    got = json.loads(Path(dl.value.path()).read_text())
    assert got == json.loads((root / "drive" / "alignment.json").read_text())
    pg.get_by_role("tab", name="Views").click()
