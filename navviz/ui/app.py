"""The navviz web tool: ``python app.py [--sessions DIR] [--session NAME] [--host H] [--port P]``.

Serves a viser page (default http://127.0.0.1:8080); every browser tab gets its own
``Page`` (state, panels, refresher). Sessions can only be opened from inside the
sessions root.
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import viser

from navviz.frame import Predictors
from navviz.ui.page import Page
from navviz.ui.panels.record import Live
from navviz.ui.security import OriginPolicy, host_warning, start_viser
from navviz.ui.sessions import list_sessions


@dataclass
class App:
    """The server and its pages (one per connected tab)."""

    server: viser.ViserServer
    sessions_root: Path
    session_name: str | None
    predictors: Predictors
    live: Live = field(default_factory=Live)  # the shared live Rerun viewer (started on demand)
    pages: dict[int, Page] = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)
    reclaimer: Reclaimer = field(default_factory=lambda: Reclaimer())
    pages_closed: int = 0  # pages of tabs that went away, closed (for the soak test)

    def stop(self) -> None:
        for p in list(self.pages.values()):
            p.close()
        self.server.stop()
        if self.live.viewer is not None:
            self.live.viewer.close()


def default_session(root: Path, wanted: str | None) -> str | None:
    """``wanted`` if given, else "demo" if present, else the first session in the root."""
    if wanted:
        return wanted
    names = [s.name for s in list_sessions(root)]
    return "demo" if "demo" in names else (names[0] if names else None)


def _one_inference_thread() -> None:
    """Run the model with one intra-op thread: the page's own threads (labels, encoding)
    and the browser share a 2-core machine, and OpenMP workers spin-waiting on a busy core
    made each inference ~25x slower in bench/bench_ui.py (470 ms vs 54 ms p50 per change)."""
    try:
        import torch
    except ImportError:  # pragma: no cover - no model stage, nothing to tune
        return
    torch.set_num_threads(1)


def build_app(sessions_root: Path, session_name: str | None = None, host: str = "127.0.0.1",
              port: int = 8080, verbose: bool = False, allow_origins: tuple[str, ...] = (),
              live: Live | None = None) -> App:
    """Start the server; pages are built as tabs connect. Websocket handshakes from another
    site's page are refused unless their origin is in ``allow_origins`` (navviz.ui.security)."""
    _one_inference_thread()
    server = start_viser(OriginPolicy.from_list(allow_origins), host=host, port=port, label="navviz",
                         verbose=verbose)
    server.gui.configure_theme(control_width="large", show_share_button=False, dark_mode=False)
    app = App(server, Path(sessions_root), default_session(Path(sessions_root), session_name), Predictors(),
              live or Live())

    @server.on_client_connect
    def _(client: Any) -> None:
        if client.client_id not in server.get_clients():
            return  # the tab closed before its page was started: build nothing
        page = Page(client, app.sessions_root, app.session_name, app.predictors, app.live)
        with app.lock:
            app.pages[client.client_id] = page
        # a tab may close while its page is built (seconds on a busy machine): viser drops the
        # client from get_clients() before it runs the disconnect callbacks, so either the
        # callback below finds the page registered, or this check sees the client gone
        if client.client_id not in server.get_clients():
            _free_page(app, client.client_id)

    @server.on_client_disconnect
    def _(client: Any) -> None:
        _free_page(app, client.client_id)

    return app


def _free_page(app: App, client_id: int) -> None:
    """Close the page of a tab that went away (whoever takes it from ``app.pages`` first)."""
    with app.lock:
        page = app.pages.pop(client_id, None)
        if page is None:
            return
        app.pages_closed += 1
    page.close()
    del page
    app.reclaimer.request()


class Reclaimer:
    """Frees closed pages at once: a page's panels and callbacks form reference cycles that only
    the cycle collector frees, and glibc keeps freed heap mapped until asked. One collection at a
    time, off the event loop; requests that arrive meanwhile coalesce into one more pass."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._running = self._again = False
        self.passes = 0  # collections run (for tests)

    def request(self) -> None:
        with self._lock:
            if self._running:
                self._again = True
                return
            self._running = True
        threading.Thread(target=self._run, name="navviz-free-page", daemon=True).start()

    def idle(self) -> bool:
        with self._lock:
            return not self._running

    def _run(self) -> None:
        while True:
            gc.collect()
            _trim_heap()
            with self._lock:
                self.passes += 1
                if not self._again:
                    self._running = False
                    return
                self._again = False


def _trim_heap() -> None:
    """Hand freed heap back to the system (glibc's malloc_trim; elsewhere nothing to do)."""
    try:
        ctypes.CDLL(None).malloc_trim(0)
    except (OSError, AttributeError):
        pass


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="app.py", description="navviz web tool: review, probe, fix alignments")
    p.add_argument("--sessions", type=Path, default=Path("sessions"), help="sessions root folder (default sessions/)")
    p.add_argument("--session", default=None, help="session to open first (default: demo, else the first)")
    p.add_argument("--host", default="127.0.0.1", help="bind address (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=8080, help="port (default 8080)")
    p.add_argument("--allow-origin", action="append", default=[], metavar="SCHEME://HOST[:PORT]",
                   help="also accept websocket connections from pages of this origin, e.g. the public "
                   "address of a reverse proxy (repeatable; default: only the page's own origin)")
    # rerun's standard script options: --connect [--url URL] streams every recording the
    # pages start into a viewer the user runs (native, or behind an SSH tunnel); --serve
    # starts navviz's own live viewer (127.0.0.1) at once; recordings are always also saved
    # under <session>/recordings/ (so --save is refused: one file per recording)
    import rerun as rr

    rr.script_add_args(p.add_argument_group("rerun options (rerun's standard script arguments)"))  # type: ignore[arg-type]
    return p.parse_args(argv)


def live_of(args: argparse.Namespace) -> Live:
    """The app's live viewer from rerun's script options."""
    from navviz.errors import NavvizError
    from navviz.log.live import DEFAULT_CONNECT_URL

    if args.save is not None or args.stdout:
        raise NavvizError("app.py: --save / --stdout: the page's recordings go to <session>/recordings/ "
                          "(add --connect [--url URL] to stream them to a viewer too)")
    url = args.url if args.url is not None else (DEFAULT_CONNECT_URL if args.connect else None)
    if url is not None and args.serve:
        raise NavvizError("app.py: give --connect/--url or --serve, not both")
    live = Live(connect_url=url)
    if args.serve:
        live.get()
    return live


def main(argv: list[str] | None = None) -> int:
    """Run the web tool until interrupted; returns the exit code."""
    args = parse_args(argv)
    if not args.sessions.is_dir():
        print(f"app.py: error: {args.sessions}: sessions root does not exist (run `make demo`)")
        return 1
    try:
        policy_origins = tuple(OriginPolicy.from_list(args.allow_origin).allowed_origins)
    except ValueError as exc:
        print(f"app.py: error: --allow-origin: {exc}", file=sys.stderr)
        return 1
    warning = host_warning(args.host, args.port)
    if warning:
        print(warning, file=sys.stderr, flush=True)
    signal.signal(signal.SIGTERM, _interrupt)  # a service manager's stop: the same clean exit as Ctrl+C
    try:
        live = live_of(args)
    except Exception as exc:  # noqa: BLE001 - one line, exit 1 (NavvizError, or the viewer did not start)
        print(f"app.py: error: {exc}", file=sys.stderr)
        return 1
    app = build_app(args.sessions, args.session, args.host, args.port, verbose=True, allow_origins=policy_origins,
                    live=live)
    try:  # (the prints inside: a SIGTERM right after "serving" is printed must still end cleanly)
        if live.viewer is not None:
            print(f"navviz: recordings stream to {live.viewer.grpc_url}", flush=True)
        print(f"navviz: serving http://{args.host}:{app.server.get_port()} (sessions from {args.sessions})", flush=True)
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:  # the live Rerun viewer is a child process holding two ports: it stops with the app
        app.stop()
    return 0


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt
