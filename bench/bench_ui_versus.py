"""The web tool as the user sees it, this checkout against a baseline checkout, in one run.

    git worktree add --detach /tmp/base 4d1c37a     # e.g. the web tool before the #19 refactor
    .venv/bin/python bench/bench_ui_versus.py --baseline /tmp/base [--sessions sessions --session demo]

Serves the same session from both checkouts (each ``app.py`` in its own process, on its own
port) and measures both in the same Chromium, only inside the page (``painted.py``'s hook:
when a camera image is *painted*), in alternating rounds (this, baseline, this, baseline ...),
so that both see the same machine load. Every view is on except the projected laser overlay
(``--laser-overlay`` adds it: the baseline 4d1c37a freezes with it, issue 21 item 1).
Prints per round and as medians, with ratios (this / baseline) and the load average:

- click "step ▶" -> new camera image painted, p50 / p90 ms (target p50 <= 150 ms), and
  -> the 3D scene drawn (the end of the animation frame that renders its update), p50;
- camera images painted per second during playback at 1x and 4x (target >= 10 at 1x), and
  the frames the page's readout advanced per second (what the server drew).
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "ui"), str(ROOT / "bench")]

import painted  # noqa: E402
from uihelpers import CHROMIUM, CHROMIUM_ARGS, choose, free_port  # noqa: E402


def load() -> str:
    return "load {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


def serve(checkout: Path, sessions: Path, session: str) -> tuple[subprocess.Popen, int]:
    """``app.py`` of ``checkout`` on a free port (its own code: PYTHONPATH is the checkout)."""
    port = free_port()
    env = dict(os.environ, PYTHONPATH=str(checkout))
    proc = subprocess.Popen([sys.executable, "app.py", "--sessions", str(sessions), "--session", session,
                             "--port", str(port)], cwd=checkout, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    t0 = time.time()
    while time.time() - t0 < 180:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return proc, port
        except OSError:
            if proc.poll() is not None:
                raise RuntimeError(f"{checkout}: app.py exited: {proc.stderr.read().decode()[-2000:]}") from None
            time.sleep(0.2)
    raise TimeoutError(f"{checkout}: app.py did not listen within 180 s")


def readout_frame(pg) -> int:  # noqa: ANN001
    """The frame number the page's timeline readout shows ("frame N / M")."""
    got = pg.evaluate(r"() => (document.body.innerText.match(/frame (\d+) \/ \d+/) || [])[1]")
    return int(got)


def open_tab(browser, port: int, image_hw: tuple[int, int], laser_overlay: bool, query: str = ""):  # noqa: ANN001, ANN201
    pg = browser.new_page(viewport={"width": 1600, "height": 1000})
    pg.set_default_timeout(120_000)
    painted.install_early(pg, image_hw)
    pg.goto(f"http://127.0.0.1:{port}" + (f"/?{query}" if query else ""))
    pg.wait_for_function("() => window.__nv && window.__nv.painted.length > 0", timeout=180_000)
    close = pg.locator("button.mantine-Notification-closeButton")
    if close.count():
        close.first.click()  # the "software WebGL" notice of a GPU-less browser
    if laser_overlay:
        pg.get_by_text("Overlays", exact=True).click()
        pg.get_by_label("Laser points projected", exact=True).check()
    painted.wait_quiet(pg)
    return pg


def clicks(pg, n: int) -> tuple[list[float], list[float]]:  # noqa: ANN001
    """ms from each press on "step ▶" to the new camera image painted, and to the 3D scene drawn."""
    out, scene = [], []
    button = pg.get_by_role("button", name="step ▶")
    for _ in range(n):
        k = pg.evaluate("() => window.__nv.presses.length")
        button.click()
        pg.wait_for_function("k => window.__nv.presses.length > k && window.__nv.painted.some("
                             "t => t > window.__nv.presses[k])", arg=k, timeout=60_000)
        out.append(pg.evaluate("k => window.__nv.painted.find(t => t > window.__nv.presses[k])"
                               " - window.__nv.presses[k]", k))
        painted.wait_quiet(pg)
        scene.append(pg.evaluate("k => (window.__nv.scene.find(t => t > window.__nv.presses[k]) ?? NaN)"
                                 " - window.__nv.presses[k]", k))
    return out, scene


def play(pg, speed: str, seconds: float) -> tuple[float, float]:  # noqa: ANN001
    """(camera images painted per second, frames the readout advanced per second)."""
    choose(pg, "Speed", speed)
    painted.wait_quiet(pg)
    f0, k0 = readout_frame(pg), pg.evaluate("() => window.__nv.painted.length")
    t0 = time.time()
    pg.get_by_role("button", name="Play").click()
    time.sleep(seconds)
    pg.get_by_role("button", name="Pause").click()
    dt = time.time() - t0
    k1 = pg.evaluate("() => window.__nv.painted.length")
    painted.wait_quiet(pg)
    return (k1 - k0) / dt, (readout_frame(pg) - f0) / dt


def measure(browser, port: int, image_hw: tuple[int, int], args: argparse.Namespace) -> dict:  # noqa: ANN001
    start, steps, seconds = args.frame, args.steps, args.play_s
    pg = open_tab(browser, port, image_hw, args.laser_overlay, args.query)
    slider_box = pg.locator("[role=slider]").first.locator(
        "xpath=ancestor::div[.//input[not(@type='hidden')]][1]//input[not(@type='hidden')]").first
    slider_box.fill(str(start))
    slider_box.press("Enter")
    pg.wait_for_function("f => document.body.innerText.includes('frame ' + f + ' /')", arg=start)
    painted.wait_quiet(pg)
    lat, scene = clicks(pg, steps)
    got = {"p50": float(np.percentile(lat, 50)), "p90": float(np.percentile(lat, 90)),
           "3D p50": float(np.nanpercentile(scene, 50)) if not np.isnan(scene).all() else float("nan")}
    for speed in ("1x", "4x"):
        got[f"painted {speed}"], got[f"server {speed}"] = play(pg, speed, seconds)
    got["load"] = os.getloadavg()[0]
    pg.close()
    return got


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", type=Path, required=True, help="checkout of the baseline commit")
    ap.add_argument("--sessions", type=Path, default=ROOT / "sessions")
    ap.add_argument("--session", default="demo")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--steps", type=int, default=15)
    ap.add_argument("--play-s", type=float, default=8.0)
    ap.add_argument("--frame", type=int, default=100, help="frame each round starts at")
    ap.add_argument("--laser-overlay", action="store_true", help="also project the laser into the camera view")
    ap.add_argument("--query", default="", help="URL query for both pages, e.g. fixedDpr=0.5 (viser's render resolution)")
    args = ap.parse_args()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # stopped: the finally below stops both servers
    sys.path.insert(0, str(ROOT))
    from navviz.session import Session

    image_hw = Session.open(args.sessions / args.session).manifest.calibration.image_hw
    print(f"session {args.session}, camera {image_hw}; this checkout {ROOT} vs baseline {args.baseline}; {load()}")
    servers = {"this": serve(ROOT, args.sessions.resolve(), args.session),
               "baseline": serve(args.baseline.resolve(), args.sessions.resolve(), args.session)}
    rows: dict[str, list[dict]] = {"this": [], "baseline": []}
    from playwright.sync_api import sync_playwright

    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            for r in range(args.rounds):
                for name in ("this", "baseline") if r % 2 == 0 else ("baseline", "this"):
                    got = measure(browser, servers[name][1], image_hw, args)
                    rows[name].append(got)
                    print(f"round {r} {name:8s}: " + ", ".join(f"{k} {v:.1f}" for k, v in got.items()), flush=True)
            browser.close()
    finally:
        for proc, _ in servers.values():
            proc.terminate()
            proc.wait(30)
    med = {n: {k: float(np.median([g[k] for g in rs])) for k in rs[0]} for n, rs in rows.items()}
    for key, unit in (("p50", "ms"), ("p90", "ms"), ("3D p50", "ms"), ("painted 1x", "/s"), ("painted 4x", "/s"),
                      ("server 1x", "/s"), ("server 4x", "/s")):
        a, b = med["this"][key], med["baseline"][key]
        print(f"{key:10s}: this {a:7.1f} {unit}, baseline {b:7.1f} {unit}, ratio this/baseline {a / max(b, 1e-9):.2f}")
    print(f"targets: click -> painted p50 <= 150 ms, >= 10 painted/s at 1x; {load()} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
