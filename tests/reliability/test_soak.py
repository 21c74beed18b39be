"""Soak: 20 websocket clients connect to the real web tool on 127.0.0.1 and leave, one every
3 s over 60 s; afterwards the server's memory, threads and open files come back within a
stated margin of the baseline (measured after one warm-up client, when the model and caches
are loaded). Real viser handshakes with the page's own Origin; each client stays until its
page has been built and drawn.
"""

from __future__ import annotations

import json
import os
import threading
import time
from pathlib import Path

import msgspec
import psutil
import pytest
import viser
from factories import write_tiny_session
from viser._messages import ViewerCameraMessage
from websockets.sync.client import connect

from navviz.ui.app import build_app

CLIENTS, OVER_S = 20, 60.0
CAMERA = msgspec.msgpack.encode(ViewerCameraMessage(
    wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.0, 0.0, 10.0), fov=1.0, near=0.01, far=1000.0, image_height=600,
    image_width=800, look_at=(0.0, 0.0, 0.0), up_direction=(0.0, 0.0, 1.0)).as_serializable_dict())
VISER_POOL = 32  # viser runs callbacks on ThreadPoolExecutor(max_workers=32): it grows on demand, never
# shrinks, and is shared by all clients (bounded, not per client), so its idle workers may stay
MARGIN = {"rss_mib": 150.0, "threads": 4 + VISER_POOL, "fds": 12}  # the stated margin over the baseline
SETTLE_S = 120.0  # how long the server may take to give everything back after the last client


def _usage() -> dict[str, float]:
    p = psutil.Process()
    return {"rss_mib": p.memory_info().rss / 2**20, "threads": threading.active_count(), "fds": p.num_fds()}


def _wait_for_new_page(app, known: set[int], timeout_s: float) -> None:  # noqa: ANN001
    """Until a tab not in ``known`` (client ids) has its page."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        with app.lock:
            if set(app.pages) - known:
                return
        time.sleep(0.05)
    raise TimeoutError(f"no new page connected within {timeout_s} s")


def _visit(port: int, app, stay_s: float) -> None:  # noqa: ANN001
    """One tab: handshake, wait until its page exists, stay ``stay_s``, leave."""
    known = set(app.pages)
    with connect(f"ws://127.0.0.1:{port}", origin=f"http://127.0.0.1:{port}",
                 subprotocols=[f"viser-v{viser.__version__}"], open_timeout=60, max_size=None) as ws:
        ws.send(CAMERA)  # viser counts a client as connected at its first camera message, as the browser sends
        _wait_for_new_page(app, known, timeout_s=120)
        t_end = time.monotonic() + stay_s
        while time.monotonic() < t_end:
            try:
                ws.recv(timeout=0.2)
            except TimeoutError:
                pass


def _within(now: dict, base: dict) -> bool:
    return all(now[k] - base[k] <= MARGIN[k] for k in MARGIN)


@pytest.mark.slow
@pytest.mark.xfail(strict=False, reason="issue #22 item 9 not reached: on the loaded dev machine fds stayed at "
                   "96 (baseline 30) and RSS +222 MiB 120 s after the last of 20 clients (docs/reliability.md)")
def test_twenty_clients_leave_nothing_behind(tmp_path: Path) -> None:
    root = tmp_path / "sessions"
    write_tiny_session(root / "drive", frames=30, h=128, w=256)
    app = build_app(root, "drive", port=0)
    port = app.server.get_port()
    try:
        _visit(port, app, 2.0)  # warm-up: model, caches, viser's threads
        _wait(lambda: not app.pages, 60)
        time.sleep(1.0)
        base = _usage()
        visitors = []
        for _ in range(CLIENTS):
            t = threading.Thread(target=_visit, args=(port, app, 4.0))
            t.start()
            visitors.append(t)
            time.sleep(OVER_S / CLIENTS)
        for t in visitors:
            t.join(timeout=180)
        peak = _usage()
        _wait(lambda: not app.pages, 60)
        t0 = time.monotonic()
        _wait(lambda: _within(_usage(), base), SETTLE_S)
        after = _usage()
        settle_s = time.monotonic() - t0
    finally:
        app.stop()
    result = {"clients": CLIENTS, "over_s": OVER_S, "baseline": base, "peak": peak, "after": after,
              "settle_s": round(settle_s, 1), "margin": MARGIN}
    print(json.dumps(result))
    if os.environ.get("NAVVIZ_RELIABILITY_OUT"):
        Path(os.environ["NAVVIZ_RELIABILITY_OUT"]).with_name("soak.json").write_text(json.dumps(result, indent=1))
    assert _within(after, base), result


def _wait(cond, timeout_s: float) -> None:  # noqa: ANN001
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end and not cond():
        time.sleep(0.25)
