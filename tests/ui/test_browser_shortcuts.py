"""The web tool in a real browser (issue 21, what a researcher misses): the alignment editor's
shortcuts (P pins the frame, Ctrl+Z undoes, Ctrl+Shift+Z redoes) and the finer scrubber (the
"Fine (± frames)" slider moves frame by frame around where it started).

One tab of Debian's Chromium (Playwright) on a drive written here.
"""

from __future__ import annotations

import pytest
from uihelpers import app, browser, geometric_tab, sessions_root, wait_for, wait_idle  # noqa: F401

from navviz.ui.panels.timeline import FINE_FRAMES

pytestmark = pytest.mark.slow


def _blur(pg) -> None:  # noqa: ANN001
    """Click plain text of the page, so the keys go to the page's shortcuts, not an input."""
    pg.keyboard.press("Escape")
    pg.locator("p").filter(has=pg.get_by_text("Legend", exact=True)).first.click()


def test_p_pins_ctrl_z_undoes_ctrl_shift_z_redoes(app, browser) -> None:  # noqa: ANN001, F811
    with geometric_tab(browser, app) as (pg, page):
        page.state.set(frame=5)
        wait_idle(page)
        pins0 = list(page.state.edit.pins)
        assert not any(p.frame == 5 for p in pins0)
        _blur(pg)
        pg.keyboard.press("p")
        wait_for(lambda: any(p.frame == 5 for p in page.state.edit.pins))
        assert len(page.state.edit.pins) == len(pins0) + 1
        pg.keyboard.press("Control+z")
        wait_for(lambda: list(page.state.edit.pins) == pins0)
        pg.keyboard.press("Control+Shift+z")
        wait_for(lambda: any(p.frame == 5 for p in page.state.edit.pins))
        pg.keyboard.press("Control+z")  # leave the module's drive as it was
        wait_for(lambda: list(page.state.edit.pins) == pins0)


def test_fine_slider_scrubs_frame_by_frame_around_its_start(app, browser) -> None:  # noqa: ANN001, F811
    """A click on the fine slider's track at +k moves k frames from where it started."""
    with geometric_tab(browser, app) as (pg, page):
        page.state.set(frame=20)
        wait_idle(page)
        track = pg.locator(".mantine-Slider-root").nth(1)  # the timeline's second slider: "Fine (± frames)"
        box = track.bounding_box()
        assert box is not None
        lo, hi = -FINE_FRAMES, FINE_FRAMES
        for k in (5, -3):
            pg.mouse.click(box["x"] + box["width"] * (k - lo) / (hi - lo), box["y"] + box["height"] / 2)
            wait_for(lambda k=k: page.state.frame == 20 + k)
