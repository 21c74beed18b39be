"""The web tool's screenshots in docs/, taken in a real tab (Playwright + Chromium):

    .venv/bin/python bench/ui_screenshots.py [--sessions sessions --session demo] [--out docs]

- ``ui-junctions.png``: the Study tab with the junction list open;
- ``ui-study.png``: the Study tab after "Scan the drive": the metric plot over the drive
  with the current frame marked, and the worst / missed lists;
- ``ui-legend.png``: the Views tab scrolled to the legend and the cost map's top view.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "ui")]

from uihelpers import CHROMIUM, CHROMIUM_ARGS, choose, free_port, open_page  # noqa: E402

from navviz.ui.app import build_app  # noqa: E402


def settle(pg, page) -> None:  # noqa: ANN001
    """The server drew everything asked for, and the tab painted it."""
    assert page.refresher.wait_drawn(page.state.revision, 300)
    pg.evaluate("() => new Promise(r => setTimeout(() => requestAnimationFrame(() => requestAnimationFrame(r)), 800))")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sessions", type=Path, default=ROOT / "sessions")
    ap.add_argument("--session", default="demo")
    ap.add_argument("--frame", type=int, default=229)
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    args = ap.parse_args()
    app = build_app(args.sessions, args.session, port=free_port())
    from playwright.sync_api import sync_playwright

    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            pg, page = open_page(browser, app, width=1600, height=1000)
            pg.set_default_timeout(300_000)
            close = pg.locator("button.mantine-Notification-closeButton")
            if close.count():
                close.first.click()  # the "software WebGL" notice of a GPU-less browser
            page.labels.compute_now(args.frame)
            page.state.set(frame=args.frame)  # (the screenshots' frame: a junction of the demo)
            settle(pg, page)
            pg.get_by_role("tab", name="Study").click()
            pg.get_by_role("button", name="Scan the drive (current probe)").click()
            pg.get_by_text("(done)").first.wait_for(timeout=600_000)
            choose(pg, "Worst IOU", page.h.study.worst.options[1])
            page.state.set(frame=args.frame)
            settle(pg, page)
            pg.screenshot(path=str(args.out / "ui-study.png"))
            pg.get_by_label("Junction", exact=True).click()
            pg.get_by_role("option").first.wait_for()
            settle(pg, page)
            pg.screenshot(path=str(args.out / "ui-junctions.png"))
            pg.keyboard.press("Escape")
            pg.get_by_role("tab", name="Views").click()
            pg.get_by_text("Legend", exact=True).first.scroll_into_view_if_needed()
            pg.get_by_text("Cost map, top view", exact=False).first.scroll_into_view_if_needed()
            pg.get_by_text("Legend", exact=True).first.scroll_into_view_if_needed()
            settle(pg, page)
            pg.screenshot(path=str(args.out / "ui-legend.png"))
            browser.close()
    finally:
        app.stop()
    print(f"wrote {args.out}/ui-study.png, ui-junctions.png, ui-legend.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
