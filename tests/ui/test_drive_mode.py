"""Drive mode in a real browser: start a closed-loop run, step it, and steer it with a fake
instruction from the probing controls (Debian's Chromium through Playwright)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from uihelpers import app, browser, choose, open_page, sessions_root  # noqa: F401

pytestmark = pytest.mark.slow
DOCS = Path(__file__).resolve().parents[2] / "docs"


def test_drive_mode_steps_the_closed_loop(app, browser) -> None:  # noqa: F811
    pg, page = open_page(browser, app, 1280, 1500)
    pg.get_by_text("Drive (closed loop)", exact=True).click()
    from navviz.drive import DriveConfig

    assert page.drive.model.value == DriveConfig.model == "rand_navi_ens"  # the closed loop's default first
    choose(pg, "Drive model", "oracle")
    pg.get_by_role("button", name="Start drive", exact=True).click()
    pg.get_by_text(re.compile("Press Step or Play")).wait_for(timeout=240_000)  # the world is built
    step = pg.get_by_role("button", name="Step", exact=True)
    for k in (1, 2, 3):
        step.click()
        pg.get_by_text(re.compile(rf"^step {k} \(")).wait_for()
    run = page.drive.run
    assert run.step == 3 and run.loop is not None
    first = run.loop.last
    assert first is not None and first.plan is not None and len(first.plan.xy_vehicle_m) > 10
    pose0 = run.loop.live.session.pose_buffer[0, :2].copy()
    # the probing controls act on the running vehicle: a fake instruction reaches its next step
    choose(pg, "Instruction", "turn left")
    step.click()
    pg.get_by_text(re.compile(r"^step 4 \(.*instruction left")).wait_for()
    last = run.loop.last
    assert last is not None and last.probe.fake == "left" and last.plan is not None and last.plan.direction == "left"
    assert np.linalg.norm(run.loop.live.session.pose_buffer[3, :2] - pose0) > 0.0  # it moved
    w = page.drive.image.image.shape[1]
    assert w > 300  # the view of the step, not the placeholder, and the page shows it
    pg.wait_for_function(f"() => [...document.images].some(i => i.naturalWidth === {w})")
    index = pg.evaluate(f"() => [...document.images].findIndex(i => i.naturalWidth === {w})")
    pg.locator("img").nth(index).evaluate("i => i.scrollIntoView({block: 'end'})")  # the whole view in the panel
    pg.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    DOCS.mkdir(exist_ok=True)
    pg.screenshot(path=str(DOCS / "drive-mode.png"))
    pg.close()
