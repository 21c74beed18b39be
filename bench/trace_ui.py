"""Where the browser's time goes: the 3D view's render cost per scene configuration, read from
the tab's own trace (Chromium's CDP tracing), beside click "step ▶" -> camera image painted.

    .venv/bin/python bench/trace_ui.py [--sessions sessions --session demo] [--query fixedDpr=1] [--steps 8]

In a browser without a GPU (software WebGL) the page reads every rendered 3D frame back
(``GLES2::ReadPixels`` on the tab's main thread, which waits for the render): the median of
those events is the render cost of one frame. Configurations, cumulative: the default view;
the cost map's relief on; relief off again; the laser hidden; the car hidden; the ground
hidden (nothing left but the empty scene). ``fixedDpr=1`` keeps viser's adaptive resolution
from changing the figures between configurations.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "ui"), str(ROOT / "bench")]

import painted  # noqa: E402
from uihelpers import CHROMIUM, CHROMIUM_ARGS, free_port, wait_for_new_page  # noqa: E402

from navviz.ui.app import build_app  # noqa: E402


def traced(pg, fn):  # noqa: ANN001, ANN201
    """(fn's result, the durations in ms of the tab's ReadPixels events while it ran)."""
    cdp = pg.context.new_cdp_session(pg)
    events: list[dict] = []
    done: list[int] = []
    cdp.on("Tracing.dataCollected", lambda e: events.extend(e["value"]))
    cdp.on("Tracing.tracingComplete", lambda e: done.append(1))
    cdp.send("Tracing.start", {"categories": "gpu,cc,toplevel", "transferMode": "ReportEvents"})
    out = fn()
    cdp.send("Tracing.end")
    while not done:
        pg.wait_for_timeout(50)  # (events are dispatched while Playwright waits)
    cdp.detach()
    return out, [e["dur"] / 1000 for e in events if e.get("name") == "GLES2::ReadPixels" and e.get("ph") == "X"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sessions", type=Path, default=ROOT / "sessions")
    ap.add_argument("--session", default="demo")
    ap.add_argument("--query", default="fixedDpr=1", help="URL query of the tab ('' for viser's adaptive resolution)")
    ap.add_argument("--steps", type=int, default=8, help="presses on 'step' per configuration")
    args = ap.parse_args()
    app = build_app(args.sessions, args.session, port=free_port())
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        with app.lock:
            before = set(app.pages)
        pg = browser.new_page(viewport={"width": 1600, "height": 1000})
        pg.set_default_timeout(120_000)
        pg.goto(f"http://127.0.0.1:{app.server.get_port()}/" + (f"?{args.query}" if args.query else ""))
        page = wait_for_new_page(app, before)
        assert page.refresher.wait_drawn(1, timeout_s=60)
        pg.get_by_text("Views", exact=True).first.wait_for()
        pg.get_by_text("Overlays", exact=True).click()
        pg.get_by_label("Laser points projected", exact=True).check()
        assert page.refresher.wait_drawn(page.state.revision, 60)
        painted.install(pg, page.state.ctx.session.manifest.calibration.image_hw)
        h = page.h.scene
        steps = [("default (cost map on the ground)", lambda: None),
                 ("+ cost map relief", lambda: page.state.set_toggles(relief=True)),
                 ("relief off again", lambda: page.state.set_toggles(relief=False)),
                 ("- laser", lambda: setattr(h.laser, "visible", False)),
                 ("- car", lambda: setattr(h.vehicle, "visible", False)),
                 ("- ground (empty scene)", lambda: setattr(h.ground, "visible", False))]
        print(f"session {args.session}, tab 1600x1000, query '{args.query}'")
        for label, change in steps:
            change()
            assert page.refresher.wait_drawn(page.state.revision, 60)
            pg.wait_for_timeout(500)
            lat, renders = traced(pg, lambda: painted.click_to_paint(pg, page, args.steps))
            print(f"{label:34s} render p50 {np.median(renders):5.1f} ms ({len(renders)} renders); "
                  f"click -> painted p50 {np.median(lat):4.0f} ms", flush=True)
        browser.close()
    app.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
