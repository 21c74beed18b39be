"""Soak: 20 websocket clients connect to the real web tool on 127.0.0.1 and leave, spread over
``NAVVIZ_SOAK_S`` seconds (default 12: the 20 overlap more than over the issue's 60 s, which is
the harder case; ``NAVVIZ_SOAK_S=60`` runs the issue's schedule). Every fourth client leaves
right after its handshake, often before its page is built (a tab closed while loading); the
others stay until a new page exists and a little longer. The 20 come in two halves of 10; after
each, no page, page thread or session file is left, RSS, threads and open files are back within a
stated margin of the baseline (measured after a warm-up burst, when the model, caches and viser's
pool are loaded), and the second half adds (almost) nothing to what the first left. The server
runs in a fresh interpreter, so what is measured is the web tool's alone, not earlier tests' heap.
Real viser handshakes with the page's own Origin.
"""

from __future__ import annotations

import gc
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import msgspec
import psutil
import viser
from factories import write_tiny_session
from viser._messages import ViewerCameraMessage
from websockets.sync.client import connect

from navviz.ui.app import App, build_app
from navviz.ui.page import Page

CLIENTS = 20
OVER_S = float(os.environ.get("NAVVIZ_SOAK_S", "12"))
STAYS_S = (0.0, 0.5, 1.0, 2.0)  # client i stays STAYS_S[i % 4] (0: leaves at once, its page may be unbuilt)
CAMERA = msgspec.msgpack.encode(ViewerCameraMessage(
    wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.0, 0.0, 10.0), fov=1.0, near=0.01, far=1000.0, image_height=600,
    image_width=800, look_at=(0.0, 0.0, 0.0), up_direction=(0.0, 0.0, 1.0)).as_serializable_dict())
VISER_POOL = 32  # viser runs callbacks on ThreadPoolExecutor(max_workers=32): it grows on demand, never
# shrinks and is shared by all clients (bounded, not per client): its idle workers may stay
MARGIN = {"rss_mib": 120.0, "navviz_threads": 0, "pool_threads": VISER_POOL, "fds": 4}  # over the baseline:
# RSS: native heap the allocator keeps (arenas of viser's grown pool, fragmentation: +33..+79 MiB
# measured after 20 clients, with no Python object or traced allocation left over); a page left
# behind (~24 MiB) is caught exactly by the page, thread and session-file checks
HALF_GROWTH_OBJECTS = 500  # the second 10 clients may leave at most this many more Python objects
# than the first 10 did (measured +8..+28; about 4 pages in flight held ~6,800 more objects)
PAGE_THREADS = ("navviz-prefetch", "navviz-scan", "navviz-drive", "navviz-refresh", "navviz-player", "navviz-free-page",
                "navviz-labels")  # the web tool's own threads (not those of other navviz parts earlier tests ran)
SETTLE_S = 60.0  # how long the server may take to finish the pages' last draws and give everything back


def _usage() -> dict[str, float]:
    p = psutil.Process()
    names = [t.name for t in threading.enumerate()]
    pool = sum(n.startswith("ThreadPoolExecutor-") for n in names)
    return {"rss_mib": round(p.memory_info().rss / 2**20, 1), "navviz_threads": sum(n.startswith(PAGE_THREADS) for n in names),
            "pool_threads": pool, "threads": len(names), "fds": p.num_fds(), "session_fds": _session_fds(),
            "py_objects": _py_objects()}


def _py_objects() -> int:
    gc.collect()
    return len(gc.get_objects())


def _session_fds() -> int:
    """Open files (and mappings) of the sessions folder: a page left behind holds its session."""
    n = 0
    for fd in os.listdir("/proc/self/fd"):
        try:
            n += "sessions" in os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            pass
    with open("/proc/self/maps") as maps:
        return n + sum("/sessions/" in line for line in maps)


def _wait_for_new_page(app: App, known: set[int], timeout_s: float) -> None:
    """Until a tab not in ``known`` (client ids) has its page."""
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        with app.lock:
            if set(app.pages) - known:
                return
        time.sleep(0.05)
    raise TimeoutError(f"no new page connected within {timeout_s} s")


def _visit(port: int, app: App, stay_s: float) -> None:
    """One tab: handshake, first camera message (viser's "connected"), then, unless ``stay_s`` is
    0, wait until a new page exists and stay ``stay_s`` receiving; leave."""
    known = set(app.pages)
    with connect(f"ws://127.0.0.1:{port}", origin=f"http://127.0.0.1:{port}",
                 subprotocols=[f"viser-v{viser.__version__}"], open_timeout=60, max_size=None) as ws:
        ws.send(CAMERA)
        if stay_s == 0.0:
            return
        _wait_for_new_page(app, known, timeout_s=120)
        t_end = time.monotonic() + stay_s
        while time.monotonic() < t_end:
            try:
                ws.recv(timeout=0.2)
            except TimeoutError:
                pass


def _run_clients(port: int, app: App, n: int, over_s: float) -> int:
    """``n`` clients, one every ``over_s / n`` seconds; returns the most pages open at once."""
    visitors, peak = [], 0
    for i in range(n):
        t = threading.Thread(target=_visit, args=(port, app, STAYS_S[i % len(STAYS_S)]))
        t.start()
        visitors.append(t)
        t_next = time.monotonic() + over_s / n
        while time.monotonic() < t_next:
            peak = max(peak, len(app.pages))
            time.sleep(0.05)
    for t in visitors:
        t.join(timeout=180)
    return max(peak, len(app.pages))


def _pages_alive() -> int:
    gc.collect()
    return sum(isinstance(o, Page) for o in gc.get_objects())


def _settled(app: App) -> bool:
    """No page registered, no page thread running, the reclaimer done, no Page object left."""
    if app.pages or not app.reclaimer.idle() or any(t.name.startswith(PAGE_THREADS) for t in threading.enumerate()):
        return False
    return _pages_alive() == 0


def _left(app: App) -> dict:
    """What keeps the server from settling (for the failure message)."""
    return {"pages": len(app.pages), "reclaimer_idle": app.reclaimer.idle(), "page_objects": _pages_alive(),
            "threads": sorted(t.name for t in threading.enumerate() if t.name.startswith("navviz-"))}


def _wait(cond, timeout_s: float) -> bool:  # noqa: ANN001
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if cond():
            return True
        time.sleep(0.25)
    return cond()


def _within(now: dict, base: dict) -> bool:
    return all(now[k] - base[k] <= MARGIN[k] for k in MARGIN) and now["session_fds"] == 0


def soak(root: Path) -> dict:
    """The soak itself, on a tiny session under ``root``: what it measured, as a JSON-able dict."""
    write_tiny_session(root / "drive", frames=20, h=96, w=192)
    app = build_app(root, "drive", port=0)
    port = app.server.get_port()
    try:
        _run_clients(port, app, 4, 2.0)  # warm-up burst: model, caches, viser's threads
        if not _wait(lambda: _settled(app), SETTLE_S):
            return {"warm_up_left": _left(app)}
        base, warm_pages = _usage(), app.pages_closed
        t0, peak_pages, settled, halves = time.monotonic(), 0, True, []
        for _ in range(2):  # two halves: what one half leaves, the other must not add to
            peak_pages = max(peak_pages, _run_clients(port, app, CLIENTS // 2, OVER_S / 2))
            peak = _usage()
            settled = _wait(lambda: _settled(app), SETTLE_S) and settled
            halves.append(_usage())
        (mid, after), soak_s = halves, time.monotonic() - t0
        left = _left(app)
    finally:
        app.stop()
    return {"clients": CLIENTS, "over_s": OVER_S, "soak_s": round(soak_s, 1), "peak_pages": peak_pages,
            "baseline": base, "peak": peak, "mid": mid, "after": after, "margin": MARGIN,
            "half_growth_objects": HALF_GROWTH_OBJECTS, "settled": settled, "left": left,
            "pages_closed": app.pages_closed - warm_pages,
            "reclaimer_passes": app.reclaimer.passes, "load_avg": os.getloadavg()}


def test_twenty_clients_leave_nothing_behind(tmp_path: Path) -> None:
    # A fresh interpreter runs the server and its clients, so RSS, threads and open files are
    # the web tool's alone: inside the whole suite the process already holds ~1.3 GB from earlier
    # tests, and the allocator's reuse of that heap swamped the margin (+195 MiB measured).
    tests_dir = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(tests_dir), os.environ.get("PYTHONPATH")]))}
    proc = subprocess.run([sys.executable, __file__, str(tmp_path / "sessions")], env=env, capture_output=True,
                          text=True, timeout=SETTLE_S * 3 + OVER_S + 300)
    assert proc.returncode == 0, f"the soak process failed (exit {proc.returncode}):\n{proc.stderr[-4000:]}"
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    print(json.dumps(result))
    assert "warm_up_left" not in result, f"the warm-up pages were not freed: {result}"
    if os.environ.get("NAVVIZ_RELIABILITY_OUT"):
        Path(os.environ["NAVVIZ_RELIABILITY_OUT"]).with_name("soak.json").write_text(json.dumps(result, indent=1))
    assert result["pages_closed"] >= CLIENTS // 2, result  # pages were really built (and freed)
    assert result["settled"], result  # every page closed, its threads ended, nothing keeps it alive
    mid, after, base = result["mid"], result["after"], result["baseline"]
    assert _within(mid, base) and _within(after, base), result
    assert after["py_objects"] - mid["py_objects"] <= HALF_GROWTH_OBJECTS, result  # no growth per client


if __name__ == "__main__":  # the child process of the test above
    print(json.dumps(soak(Path(sys.argv[1]))))
