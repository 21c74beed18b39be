"""The web tool in a real browser (issue 21, item 9): at 1280 x 800, the car in the 3D view is
not hidden behind a panel (with the controls floating, they covered the middle of the 3D
canvas, where the chase view puts the car), and compare mode's tiles are as wide as the camera
view (side by side, they were a strip a third as wide).

One tab of Debian's Chromium (Playwright) on a drive written here.
"""

from __future__ import annotations

import numpy as np
import pytest
from uihelpers import app, browser, geometric_tab, sessions_root  # noqa: F401

from navviz.ui.panels import scene

pytestmark = pytest.mark.slow

# the 8 corners of the car's box in the vehicle frame (scene.build: 4.5 x 1.8 x 1.5 m, centre 1.4 m ahead)
CAR_CORNERS_M = np.array([[1.4 + sx * 2.25, sy * 0.9, 0.75 + sz * 0.75]
                          for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])


def project(points_m: np.ndarray, position: np.ndarray, look_at: np.ndarray, up: np.ndarray, fov_rad: float,
            canvas: dict) -> np.ndarray:
    """(N, 2) page pixels of ``points_m`` seen by a pinhole camera at ``position`` looking at
    ``look_at`` (vertical field of view ``fov_rad``) that fills the ``canvas`` box."""
    f = (look_at - position) / np.linalg.norm(look_at - position)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = points_m - position
    z = d @ f
    assert np.all(z > 0), "the car is in front of the camera"
    k = (canvas["height"] / 2) / np.tan(fov_rad / 2)
    x = canvas["x"] + canvas["width"] / 2 + k * (d @ r) / z
    y = canvas["y"] + canvas["height"] / 2 - k * (d @ u) / z
    return np.stack([x, y], axis=1)


def test_the_car_is_not_hidden_behind_a_panel_at_1280x800(app, browser) -> None:  # noqa: ANN001, F811
    with geometric_tab(browser, app) as (pg, page):
        assert pg.viewport_size == {"width": 1280, "height": 800}
        cam = page.client.camera
        assert np.allclose(cam.position, scene.CHASE_POSITION_M, atol=1e-3), "the tab opens in the chase view"
        canvas = pg.evaluate("""() => {
            const c = [...document.querySelectorAll('canvas')].sort((a, b) =>
                b.clientWidth * b.clientHeight - a.clientWidth * a.clientHeight)[0];  // the 3D view
            const r = c.getBoundingClientRect();
            return {x: r.x, y: r.y, width: r.width, height: r.height};
        }""")
        corners = project(CAR_CORNERS_M, np.asarray(cam.position, float), np.asarray(cam.look_at, float),
                          np.asarray(cam.up_direction, float), float(cam.fov), canvas)
        centre = corners.mean(axis=0)
        hits = pg.evaluate("""(pts) => pts.map(([x, y]) => {
            const e = document.elementFromPoint(x, y);
            return e ? e.tagName + (e.closest('.mantine-Paper-root, [class*=Panel]') ? ' in a panel' : '') : 'none';
        })""", [[float(x), float(y)] for x, y in [*corners, centre]])
        assert all(h == "CANVAS" for h in hits), f"car corners at {np.round(corners).tolist()}: {hits}"


def test_each_compare_tile_is_as_wide_as_the_camera_view(app, browser) -> None:  # noqa: ANN001, F811
    """Item 9's other half: compare mode's three tiles (go straight, left, right) stacked, each as
    wide as the camera view above them (side by side, they were a strip a third as wide)."""
    with geometric_tab(browser, app) as (pg, page):
        pg.get_by_label("Compare straight / left / right", exact=True).check()
        h, w = page.state.ctx.session.manifest.calibration.image_hw
        box = pg.wait_for_function("""([w, h]) => {
            const label = [...document.querySelectorAll('*')].find(e => e.childElementCount === 0 &&
                e.textContent.startsWith('Compare, top to bottom'));
            if (!label) return null;
            const imgs = [...document.querySelectorAll('img')];
            const after = imgs.filter(i => label.compareDocumentPosition(i) & Node.DOCUMENT_POSITION_FOLLOWING);
            const cmp = after[0], cam = imgs.find(i => i.naturalWidth === w && i.naturalHeight === h);
            if (!cam || !cmp || !cmp.complete || cmp.naturalWidth < 2 || cmp.getBoundingClientRect().width < 1) return null;
            const r = (i) => ({w: i.getBoundingClientRect().width, nw: i.naturalWidth, nh: i.naturalHeight});
            return {cmp: r(cmp), cam: r(cam)};
        }""", arg=[int(w), int(h)], timeout=60_000).json_value()
        cmp, cam = box["cmp"], box["cam"]
        q = (cmp["nw"] / cmp["nh"]) / (w / h)  # tile columns / tile rows of the compare image
        columns = round(float(np.sqrt(3 * q)))  # columns x rows = 3 tiles
        assert columns * round(3 / columns) == 3
        assert cmp["w"] / columns >= 0.9 * cam["w"], f"a tile is {cmp['w'] / columns:.0f} px wide, the camera {cam['w']:.0f}"
