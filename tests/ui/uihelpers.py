"""Fixtures and helpers of the web-tool tests (imported by the test modules): a sessions root, the app on a free port, Chromium."""

from __future__ import annotations

import contextlib
import socket
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from factories import require_tool, write_tiny_session

from navviz.ui.app import App, build_app
from navviz.ui.page import Page

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
ARTIFACTS = Path(__file__).resolve().parents[2] / "artifacts"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def sessions_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A root with one camera-sized drive ("drive") and one broken folder ("broken")."""
    root = tmp_path_factory.mktemp("sessions")
    write_tiny_session(root / "drive", frames=40, h=314, w=648)
    (root / "broken").mkdir()
    (root / "broken" / "manifest.json").write_text("{ not json")
    return root


@pytest.fixture(scope="module")
def app(sessions_root: Path) -> Iterator[App]:
    a = build_app(sessions_root, "drive", port=free_port())
    yield a
    a.stop()


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    require_tool(CHROMIUM)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


def choose(pg: object, label: str, option: str) -> None:
    """Pick ``option`` in the viser dropdown labelled ``label``, as a user would."""
    pg.get_by_label(label, exact=True).click()
    pg.get_by_role("option", name=option, exact=True).click()


def wait_for_new_page(app: App, known: set[int], timeout_s: float = 120.0) -> Page:
    """The server's Page of the first tab that connects and is not in ``known`` (client ids)."""
    t0 = time.time()
    while time.time() - t0 < timeout_s:
        with app.lock:
            new = [p for cid, p in app.pages.items() if cid not in known]
        if new:
            return new[0]
        time.sleep(0.05)
    raise TimeoutError(f"no new page connected within {timeout_s} s")


def open_page(browser: object, app: App, width: int = 1280, height: int = 800, init_script: str | None = None) -> tuple:
    """A new tab on the app: (playwright page, the server's Page made for it), first drawn.
    ``init_script`` runs in the tab before the page's own scripts."""
    with app.lock:
        before = set(app.pages)
    pg = browser.new_page(viewport={"width": width, "height": height})
    pg.set_default_timeout(120_000)  # software WebGL on a busy 2-core machine is slow
    if init_script is not None:
        pg.add_init_script(init_script)
    pg.goto(f"http://127.0.0.1:{app.server.get_port()}")
    page = wait_for_new_page(app, before)
    assert page.refresher.wait_drawn(1, timeout_s=60)
    pg.get_by_text("Views", exact=True).first.wait_for()
    # the first frames compile the scene's shaders (seconds with software WebGL): wait for them
    pg.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    return pg, page


@contextlib.contextmanager
def geometric_tab(browser: object, app: App, init_script: str | None = None) -> Iterator[tuple]:
    """``open_page`` with the geometric baseline chosen in the page (no network), drawn; the
    tab is closed once its last redraw is done."""
    pg, page = open_page(browser, app, init_script=init_script)
    choose(pg, "Model variant", "geometric")
    wait_for(lambda: page.state.probe.variant == "geometric")
    assert page.refresher.wait_drawn(page.state.revision, 60)
    try:
        yield pg, page
    finally:
        assert page.refresher.wait_drawn(page.state.revision, 60)
        pg.close()


class HoldingRelay:
    """A TCP relay in front of the app that can hold what the browser sends (all of it, in
    order) while what the server sends still flows: network latency on the browser's side,
    on demand, to make a race between the two directions certain in a test."""

    def __init__(self, target_port: int) -> None:
        import threading

        self.target_port = target_port
        self.lock = threading.Lock()
        self.holding = False
        self.held: list[tuple[socket.socket, bytes]] = []
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen()
        self.port = int(self.listener.getsockname()[1])
        self._closed = False
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        import threading

        while not self._closed:
            try:
                browser_side, _ = self.listener.accept()
            except OSError:
                return
            server_side = socket.create_connection(("127.0.0.1", self.target_port))
            threading.Thread(target=self._pump, args=(browser_side, server_side, True), daemon=True).start()
            threading.Thread(target=self._pump, args=(server_side, browser_side, False), daemon=True).start()

    def _pump(self, src: socket.socket, dst: socket.socket, from_browser: bool) -> None:
        try:
            while data := src.recv(65536):
                with self.lock:
                    if from_browser and self.holding:
                        self.held.append((dst, data))
                    else:
                        dst.sendall(data)
        except OSError:
            pass
        finally:
            for s in (src, dst):
                try:
                    s.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass

    def hold(self) -> None:
        with self.lock:
            self.holding = True

    def held_bytes(self) -> int:
        with self.lock:
            return sum(len(d) for _, d in self.held)

    def release(self) -> None:
        """Send everything held, in order, and let the browser's bytes flow again."""
        with self.lock:
            for dst, data in self.held:
                dst.sendall(data)
            self.held.clear()
            self.holding = False

    def close(self) -> None:
        self._closed = True
        self.listener.close()


def wait_for(cond, timeout_s: float = 60.0) -> None:  # noqa: ANN001
    """Poll ``cond()`` until it is true; fail after ``timeout_s``."""
    t0 = time.time()
    while not cond():
        if time.time() - t0 > timeout_s:
            raise AssertionError("condition not reached in time")
        time.sleep(0.05)


def wait_idle(page, timeout_s: float = 60.0) -> None:  # noqa: ANN001
    """Until the refresher has drawn the newest state."""
    assert page.refresher.wait_drawn(page.state.revision, timeout_s), "the tab stopped drawing"
