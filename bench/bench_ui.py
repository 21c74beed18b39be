"""Responsiveness of the web tool, driven through a real browser tab (Playwright + Chromium).

    .venv/bin/python bench/bench_ui.py [--sessions sessions --session demo] [--changes 30] [--play-s 10]

Starts the app in this process on a free port, opens a tab in /usr/bin/chromium and
changes controls the way a user does (instruction dropdown, step buttons), then plays.
Prints, server side:

- control change -> views pushed (p50 / p90 ms): from the GUI callback's state change
  to the end of the redraw (recompute through the core, inference included, + push);
- the redraw alone, and beside it the baseline measured in the same run: the core
  pipeline ``compute_frame`` on the same frames without the page (ratio = UI overhead; below 1
  when what the page keeps between redraws saves more than drawing costs);
- the stage split in CPU time (wall figures on a shared machine are noisy): per computed
  result the core stages (read, instruction, predict, costmap, metrics), per redraw the
  drawing + sending parts (panels, views, scene, record, send), medians; and the server
  process's whole CPU time per redraw (websocket thread, label worker and all);
- the predictor's forward, fused (BatchNorm folded, channels-last) against the plain eval
  generator in the same run;
- playback: frames drawn per second at 8x speed (the player waits for each redraw);
- in the page (``painted.py``, every view on): click "step" -> new camera image painted
  (p50 / p90 ms) and camera images painted per second during playback at 1x / 2x / 4x,
  beside the frames the server drew (targets: p50 <= 150 ms, >= 10 painted/s at 1x).

Targets (issue 6): p50 <= 50 ms per change, playback >= 20 frames/s.
Without --session, a camera-sized synthetic drive is written to a temporary folder.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "ui"), str(ROOT / "bench")]

import painted  # noqa: E402
from uihelpers import CHROMIUM, CHROMIUM_ARGS, choose, free_port, open_page  # noqa: E402

from navviz.frame import FrameCache  # noqa: E402
from navviz.ui.app import build_app  # noqa: E402
from navviz.ui.pipeline import compute_frame  # noqa: E402
from navviz.ui.state import MAX_PUSH_HZ  # noqa: E402


def pct(v: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(v), q)) if v else float("nan")


def session_root(args: argparse.Namespace) -> tuple[Path, str]:
    if args.session:
        return args.sessions, args.session
    from factories import write_tiny_session

    root = Path(tempfile.mkdtemp(prefix="bench_ui_"))
    write_tiny_session(root / "drive", frames=200, h=314, w=648)
    return root, "drive"


def stage_split(rows: list[dict[str, float]]) -> str:
    """'stage p50 ms' for each key of the rows (CPU ms dicts), plus their sum."""
    if not rows:
        return "(none)"
    keys = list(dict.fromkeys(k for r in rows for k in r))
    med = {k: pct([r.get(k, 0.0) for r in rows], 50) for k in keys}
    total = pct([sum(r.values()) for r in rows], 50)
    return ", ".join(f"{k} {v:.1f}" for k, v in med.items()) + f" | total p50 {total:.1f} ms"


def forward_baseline(page) -> str:  # noqa: ANN001
    """The predictor's fused forward against the plain eval generator, CPU ms, same run."""
    import torch

    from navviz.frame import is_baseline

    if is_baseline(page.state.probe.variant):
        return f"{page.state.probe.variant}: no network"
    pred = page.predictors.model(page.state.probe.variant)
    x = np.random.default_rng(0).uniform(-1, 1, (1, 6, *pred.input_hw)).astype(np.float32)

    def plain() -> None:
        with torch.inference_mode():
            pred.generator(torch.from_numpy(x))

    def cpu_ms(fn, n: int = 40) -> float:  # noqa: ANN001
        fn()
        out = []
        for _ in range(n):
            c = time.thread_time()
            fn()
            out.append(1000 * (time.thread_time() - c))
        return float(np.median(out))

    fused, base = cpu_ms(lambda: pred.forward(x)), cpu_ms(plain)
    return f"fused {fused:.2f} ms vs plain eval generator {base:.2f} ms CPU ({base / max(fused, 1e-9):.2f}x)"


def drive_controls(pg, page, n: int) -> list[float]:  # noqa: ANN001
    """Alternate instruction changes and frame steps; latency of each change's redraw."""
    out = []
    for k in range(n):
        before = len(page.meter.latency_ms)
        if k % 2 == 0:
            choose(pg, "Instruction", "turn left" if k % 4 == 0 else "aligned route")
        else:
            pg.get_by_role("button", name="step ▶").click()
        t0 = time.time()
        while len(page.meter.latency_ms) == before and time.time() - t0 < 60:
            time.sleep(0.01)
        assert page.refresher.wait_drawn(page.state.revision, 60)
        out.extend(list(page.meter.latency_ms)[before:])
    return out


def screenshots(pg, page, folder: Path) -> None:  # noqa: ANN001
    """The main view, then compare mode, once the labels and the page have settled."""
    folder.mkdir(parents=True, exist_ok=True)
    close = pg.locator("button.mantine-Notification-closeButton")
    if close.count():
        close.first.click()  # the "software WebGL" notice of a GPU-less browser
    page.labels.compute_now(page.state.frame)
    page.state.set()
    assert page.refresher.wait_drawn(page.state.revision, 120)
    time.sleep(2.0)
    pg.screenshot(path=str(folder / "main.png"))
    pg.get_by_label("Compare straight / left / right", exact=True).check()
    t0 = time.time()
    while not page.state.probe.compare and time.time() - t0 < 60:
        time.sleep(0.05)
    assert page.refresher.wait_drawn(page.state.revision, 120)
    time.sleep(2.0)
    pg.screenshot(path=str(folder / "compare.png"))
    pg.get_by_label("Compare straight / left / right", exact=True).uncheck()
    assert page.refresher.wait_drawn(page.state.revision, 120)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sessions", type=Path, default=ROOT / "sessions")
    ap.add_argument("--session", default=None)
    ap.add_argument("--changes", type=int, default=30)
    ap.add_argument("--play-s", type=float, default=10.0)
    ap.add_argument("--frame", type=int, default=0, help="frame to start at (and to take the screenshots at)")
    ap.add_argument("--screenshots", type=Path, default=None, help="folder for main.png and compare.png")
    args = ap.parse_args()
    root, name = session_root(args)
    app = build_app(root, name, port=free_port())
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        pg, page = open_page(browser, app, width=1600, height=1000)
        print(f"session {name}: {page.state.ctx.session.num_frames} frames, variant {page.state.probe.variant}")
        if args.frame:
            page.state.set(frame=args.frame)  # (the bench's own start position, not a user action)
            assert page.refresher.wait_drawn(page.state.revision, 120)
        if args.screenshots:
            screenshots(pg, page, args.screenshots)
        draws0 = len(page.meter.redraw_ms)
        cpu0 = len(page.meter.redraw_cpu_ms)
        comp0, push0 = len(page.meter.compute_cpu_ms), len(page.meter.push_cpu_ms)
        proc0 = time.process_time()
        lat = drive_controls(pg, page, args.changes)
        proc = time.process_time() - proc0
        draws = list(page.meter.redraw_ms)[draws0:]
        cpu = list(page.meter.redraw_cpu_ms)[cpu0:]
        comp = list(page.meter.compute_cpu_ms)[comp0:]
        pushes = list(page.meter.push_cpu_ms)[push0:]
        # baseline in the same run: the core pipeline alone on the frames just shown
        ctx, probe = page.state.ctx, page.state.probe
        base = []
        for f in range(min(args.changes // 2 + 1, ctx.session.num_frames)):
            fresh = replace(ctx, stages=replace(ctx.stages, cache=FrameCache()))  # nothing kept from the page
            t0 = time.perf_counter()
            compute_frame(fresh, f, probe)
            base.append(1000 * (time.perf_counter() - t0))
        load = os.getloadavg()
        print(f"control change -> views pushed: p50 {pct(lat, 50):.1f} ms, p90 {pct(lat, 90):.1f} ms "
              f"({len(lat)} redraws; target p50 <= 50 ms)")
        print(f"redraw alone: p50 {pct(draws, 50):.1f} ms; core compute_frame baseline p50 {pct(base, 50):.1f} ms; "
              f"ratio {pct(draws, 50) / max(pct(base, 50), 1e-9):.2f}x")
        print(f"redraw CPU time (refresher thread): p50 {pct(cpu, 50):.1f} ms, p90 {pct(cpu, 90):.1f} ms; "
              f"server process CPU {1000 * proc / max(len(lat), 1):.1f} ms per redraw (all threads); "
              f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} on {os.cpu_count()} cores")
        print(f"stage split, CPU ms p50 -- compute ({len(comp)} results): {stage_split(comp)}")
        print(f"stage split, CPU ms p50 -- drawing + sending ({len(pushes)} redraws): {stage_split(pushes)}")
        push = list(page.meter.push_ms)[push0:]
        print(f"drawing + sending the views (part of each redraw): wall p50 {pct(push, 50):.1f} ms")
        print(f"predictor forward: {forward_baseline(page)}")
        choose(pg, "Speed", "8x")
        page.player.max_push_hz = float("inf")  # every frame pushed: how fast the server draws (the
        # browser's playback skips frames above navviz.ui.state.MAX_PUSH_HZ; measured in the page below)
        n0, c0 = page.meter.frames_played, len(page.meter.redraw_cpu_ms)
        comp0, push0, hits0, proc0 = len(page.meter.compute_cpu_ms), len(page.meter.push_cpu_ms), page.meter.prefetch_hits, time.process_time()
        dt = painted.play_for(pg, page, args.play_s)
        frames = page.meter.frames_played - n0
        fps = frames / dt
        proc = time.process_time() - proc0
        play_cpu = list(page.meter.redraw_cpu_ms)[c0:]
        print(f"playback at 8x: {fps:.1f} frames/s drawn (target >= 20); {page.meter.prefetch_hits - hits0} of {frames} "
              f"frames computed ahead on the prefetch thread; refresher CPU p50 {pct(play_cpu, 50):.1f} ms per frame; "
              f"server process CPU {1000 * proc / max(frames, 1):.1f} ms per frame ({100 * proc / dt:.0f} % of a core); "
              f"load average {os.getloadavg()[0]:.1f}")
        print(f"playback stage split, CPU ms p50 -- compute: {stage_split(list(page.meter.compute_cpu_ms)[comp0:])}")
        print(f"playback stage split, CPU ms p50 -- drawing + sending: {stage_split(list(page.meter.push_cpu_ms)[push0:])}")
        page.player.max_push_hz = MAX_PUSH_HZ
        # what the user sees: measured in the page (bench/painted.py), every view on
        pg.get_by_text("Overlays", exact=True).click()
        pg.get_by_label("Laser points projected", exact=True).check()
        assert page.refresher.wait_drawn(page.state.revision, 60)
        for line in painted.report(pg, page, steps=args.changes, seconds=args.play_s):
            print(line, f"(load average {os.getloadavg()[0]:.1f})")
        browser.close()
    app.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
