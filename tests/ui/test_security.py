"""The web tool refuses websocket handshakes from another site's page (and DNS rebinding),
accepts its own page and the --allow-origin list, and warns on a non-loopback bind address.
Real handshakes with the ``websockets`` client against the real app."""

from __future__ import annotations

import inspect
import socket
from pathlib import Path

import pytest
import viser
import websockets.asyncio.server as ws_server
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from navviz.ui.app import build_app, main
from navviz.ui.security import OriginPolicy, host_warning, normalise_origin

SUBPROTOCOL = f"viser-v{viser.__version__}"


@pytest.fixture
def app(tmp_path: Path):
    (tmp_path / "sessions").mkdir()
    a = build_app(tmp_path / "sessions", port=0, allow_origins=("https://viz.example.org",))
    yield a
    a.stop()


def _handshake(port: int, origin: str | None, host: str | None = None) -> int:
    """HTTP status of a websocket handshake (101 when the connection opened)."""
    sock = socket.create_connection(("127.0.0.1", port), timeout=20)  # Host header from the URI below
    try:
        with connect(f"ws://{host or f'127.0.0.1:{port}'}", sock=sock, origin=origin, subprotocols=[SUBPROTOCOL],
                     open_timeout=20) as ws:
            ws.recv(timeout=20)  # the server talks: the connection is live
            return 101
    except InvalidStatus as exc:
        return exc.response.status_code


def test_foreign_origin_refused_and_no_page_built(app) -> None:
    port = app.server.get_port()
    assert _handshake(port, "http://evil.example") == 403
    assert _handshake(port, "null") == 403
    assert app.pages == {}


def test_dns_rebinding_refused(app) -> None:
    """The attacker's own name in both headers: same-origin, but not an address we serve."""
    port = app.server.get_port()
    assert _handshake(port, f"http://evil.example:{port}", host=f"evil.example:{port}") == 403


def test_own_origin_and_allowed_origin_accepted(app) -> None:
    port = app.server.get_port()
    assert _handshake(port, f"http://127.0.0.1:{port}") == 101
    assert _handshake(port, f"http://localhost:{port}", host=f"localhost:{port}") == 101
    assert _handshake(port, "https://viz.example.org", host="viz.example.org") == 101
    assert _handshake(port, None) == 101  # not a browser: no Origin header


def test_policy_rules() -> None:
    p = OriginPolicy.from_list(["HTTPS://Viz.Example.org:443/"])
    assert p.allowed_origins == {"https://viz.example.org"}
    assert p.refusal("http://127.0.0.1:8080", "127.0.0.1:8080") is None
    assert p.refusal("http://127.0.0.1:8081", "127.0.0.1:8080") is not None  # another local port's page
    assert p.refusal("http://[::1]:8080", "[::1]:8080") is None
    with pytest.raises(ValueError):
        normalise_origin("viz.example.org")


def test_viser_private_api_still_used() -> None:
    """start_viser relies on viser building its websocket server through
    ``websockets.asyncio.server.serve(..., process_request=...)``: fails when viser changes it."""
    src = inspect.getsource(viser.infra.WebsockServer)
    assert "websockets.asyncio.server.serve(" in src and "process_request=" in src
    assert callable(ws_server.serve)


def test_non_loopback_host_warns(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert host_warning("127.0.0.1", 8080) is None and host_warning("::1", 8080) is None
    assert host_warning("localhost", 8080) is None
    for host in ("0.0.0.0", "192.168.1.5", "myhost"):
        w = host_warning(host, 8080)
        assert w and "not a loopback address" in w and "anyone who can reach this machine" in w
    assert main(["--sessions", str(tmp_path / "none"), "--host", "0.0.0.0"]) == 1  # no root: exits first
    assert main(["--sessions", str(tmp_path), "--allow-origin", "not-an-origin"]) == 1
    assert "--allow-origin" in capsys.readouterr().err
