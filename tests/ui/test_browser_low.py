"""The web tool in a real browser (issue 21, the low items): the legend of the 3D cost map and
the map markers is on the page; the active offset preset is shown, and turns to "custom" once
a field is edited; the GPS offset fields state their sign convention; new drives appear after
"Rescan sessions" without a reload; metrics read in percent, as the README writes them.

One tab of Debian's Chromium (Playwright) on drives written here.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from factories import write_tiny_session
from playwright.sync_api import expect
from uihelpers import app, browser, geometric_tab, sessions_root, wait_for  # noqa: F401

pytestmark = pytest.mark.slow


def test_legend_and_metrics_in_percent(app, browser) -> None:  # noqa: ANN001, F811
    with geometric_tab(browser, app) as (pg, page):
        assert page.labels.compute_now(10) is not None  # the metrics need the frame's weak label
        page.state.set(frame=10)
        assert page.refresher.wait_drawn(page.state.revision, 60)
        legend = pg.locator("p").filter(has=pg.get_by_text("Legend", exact=True)).first
        legend.wait_for()
        text = legend.inner_text()
        for part in ("colour = potential", "unseen", "laser obstacles", "Grey box = the car", "Map panel"):
            assert part in text, f"the legend says {part!r}"
        table = pg.locator("table").filter(has_text="cover_rate").first
        table.wait_for()
        cells = table.locator("tbody tr").first.locator("td")
        expect(cells.nth(0)).to_have_text(re.compile(r"^\d+\.\d %$"), timeout=30_000)  # IOU
        expect(cells.nth(1)).to_have_text(re.compile(r"^\d+\.\d %$"))  # cover_rate


def test_active_offset_preset_is_shown_and_becomes_custom(app, browser) -> None:  # noqa: ANN001, F811
    with geometric_tab(browser, app) as (pg, page):
        pg.get_by_text("active offset: none", exact=False).wait_for()
        pg.get_by_role("button", name="minor", exact=True).click()
        pg.get_by_text(re.compile(r"active offset: minor \(\d+-\d+ % of the instruction\)")).wait_for()
        lat = pg.get_by_label("GPS lateral (m)", exact=True)
        lat.fill("1.5")
        lat.press("Enter")
        wait_for(lambda: page.state.probe.lateral_m == 1.5)
        pg.get_by_text("active offset: custom", exact=False).wait_for()


def test_gps_offset_fields_state_their_sign(app, browser) -> None:  # noqa: ANN001, F811
    with geometric_tab(browser, app) as (pg, _):
        for label, says in (("GPS lateral (m)", "to the LEFT of the route heading"),
                            ("GPS longitudinal (m)", "AHEAD along the route heading"),
                            ("GPS heading (deg)", "counter-clockwise")):
            pg.get_by_label(label, exact=True).hover()
            pg.get_by_text(says, exact=False).first.wait_for(timeout=20_000)
            pg.mouse.move(0, 0)


def test_rescan_lists_a_drive_added_after_the_page_opened(app, browser, sessions_root: Path) -> None:  # noqa: ANN001, F811
    with geometric_tab(browser, app) as (pg, page):
        write_tiny_session(sessions_root / "added_later", frames=12, h=314, w=648, seed=3)
        pg.get_by_role("button", name="↻ Rescan sessions").click()
        wait_for(lambda: any("added_later" in o for o in page.h.sessions.dropdown.options))
        pg.get_by_label("Drive", exact=True).click()
        pg.get_by_role("option", name=re.compile(r"^added_later")).wait_for()
        pg.keyboard.press("Escape")
        assert page.state.session_name == "drive", "the open drive stays chosen"


def test_cost_map_top_view_is_shown_beside_the_3d_one(app, browser) -> None:  # noqa: ANN001, F811
    """What a researcher misses: a flat top view of the cost map, drawn when paused."""
    from navviz.ui import seams

    with geometric_tab(browser, app) as (pg, page):
        page.state.set(frame=8)
        assert page.refresher.wait_drawn(page.state.revision, 60)
        res = page.last_result
        assert res is not None and res.frame == 8 and res.cost_map is not None
        want = seams.cost_map_top_view(res.cost_map, res.future_vehicle_xy_m, res.planned_vehicle_xy_m)
        assert want is not None
        size = pg.wait_for_function("""([w, h]) => {
            const label = [...document.querySelectorAll('*')].find(e => e.childElementCount === 0 &&
                e.textContent.startsWith('Cost map, top view'));
            const img = label && [...document.querySelectorAll('img')].find(i =>
                label.compareDocumentPosition(i) & Node.DOCUMENT_POSITION_FOLLOWING);
            return img && img.complete && img.naturalWidth === w && img.naturalHeight === h
                && img.getBoundingClientRect().width > 100 ? [img.naturalWidth, img.naturalHeight] : null;
        }""", arg=[int(want.shape[1]), int(want.shape[0])], timeout=60_000).json_value()
        assert size == [want.shape[1], want.shape[0]]
