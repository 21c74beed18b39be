"""Who may drive the web tool: a websocket handshake check, and the bind-address warning.

A browser lets any web page open a websocket to ``127.0.0.1``; viser 1.1.1 checks no
``Origin``, so a page on another site could save alignments or start recordings. The check
here refuses a websocket handshake (HTTP 403) unless its ``Origin`` is the page's own or in
the ``--allow-origin`` list (a reverse proxy's public origin), and unless its ``Host`` is an
IP literal, ``localhost`` or an allowed origin's host (a DNS-rebinding page has its own host
name in both headers). A handshake without ``Origin`` (not a browser) passes the Origin check.

viser offers no hook for this, so ``start_viser`` wraps one private detail, in one place:
viser's ``infra.WebsockServer`` calls ``websockets.asyncio.server.serve(...,
process_request=...)`` while ``ViserServer`` is constructed. ``start_viser`` swaps that
function for the construction only, puts the check in front of viser's ``process_request``,
and refuses to return a server where the check was not installed (fail closed).
``tests/ui/test_security.py`` fails when viser changes this.
"""

from __future__ import annotations

import http
import ipaddress
import sys
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlsplit

import viser
import websockets.asyncio.server as ws_server

LOOPBACK_NAMES = frozenset({"localhost"})
_PATCH_LOCK = threading.Lock()


def normalise_origin(origin: str) -> str:
    """``scheme://host[:port]`` in lower case, default ports dropped; ValueError if not one."""
    parts = urlsplit(origin.strip())
    if parts.scheme not in ("http", "https") or not parts.hostname or parts.path not in ("", "/"):
        raise ValueError(f"not an origin (scheme://host[:port]): {origin!r}")
    default = {"http": 80, "https": 443}[parts.scheme]
    port = "" if parts.port in (None, default) else f":{parts.port}"
    host = parts.hostname if ":" not in parts.hostname else f"[{parts.hostname}]"
    return f"{parts.scheme}://{host.lower()}{port}"


def _host_of(netloc: str) -> str:
    return (urlsplit(f"//{netloc}").hostname or "").lower()


def _is_ip_literal(host: str) -> bool:
    try:
        ipaddress.ip_address(host)
    except ValueError:
        return False
    return True


@dataclass(frozen=True)
class OriginPolicy:
    """The origins allowed besides the page's own (normalised, see ``normalise_origin``)."""

    allowed_origins: frozenset[str] = frozenset()

    @classmethod
    def from_list(cls, origins: Iterable[str]) -> OriginPolicy:
        return cls(frozenset(normalise_origin(o) for o in origins))

    def refusal(self, origin: str | None, host: str | None) -> str | None:
        """Why a handshake with these ``Origin`` / ``Host`` headers is refused, or None."""
        allowed_hosts = {_host_of(urlsplit(o).netloc) for o in self.allowed_origins}
        if origin is not None:
            try:
                norm = normalise_origin(origin)
            except ValueError:
                return f"Origin {origin!r} is not an http(s) origin"
            if norm in self.allowed_origins:
                return None
            if host is None or norm.split("://", 1)[1] != normalise_origin(f"http://{host}").split("://", 1)[1]:
                return f"Origin {origin!r} is not this page's (Host {host!r}) nor allowed by --allow-origin"
        hostname = _host_of(host or "")
        if not (_is_ip_literal(hostname) or hostname in LOOPBACK_NAMES or hostname in allowed_hosts):
            return f"Host {host!r} is neither an IP address, localhost nor an --allow-origin host"
        return None


def _guard(policy: OriginPolicy, inner: Callable[..., Any] | None) -> Callable[..., Any]:
    """A ``process_request`` that refuses foreign websocket handshakes, then runs ``inner``."""

    def process_request(connection: Any, request: Any) -> Any:
        if any(v.lower() == "websocket" for v in request.headers.get_all("Upgrade")):
            origins, hosts = request.headers.get_all("Origin"), request.headers.get_all("Host")
            why = ("repeated Origin or Host header" if len(origins) > 1 or len(hosts) != 1
                   else policy.refusal(origins[0] if origins else None, hosts[0]))
            if why is not None:
                print(f"navviz: refused a websocket connection: {why}", file=sys.stderr, flush=True)
                return connection.respond(http.HTTPStatus.FORBIDDEN, f"Forbidden: {why}\n")
        return inner(connection, request) if inner is not None else None

    return process_request


def start_viser(policy: OriginPolicy, **kwargs: Any) -> viser.ViserServer:
    """``viser.ViserServer(**kwargs)`` with the handshake check of ``policy`` installed."""
    installed: list[bool] = []
    original = ws_server.serve

    def serve(*args: Any, **kw: Any) -> Any:
        kw["process_request"] = _guard(policy, kw.get("process_request"))
        installed.append(True)
        return original(*args, **kw)

    with _PATCH_LOCK:
        ws_server.serve = serve  # type: ignore[misc, assignment]  # (websockets' serve is a class)
        try:
            server = viser.ViserServer(**kwargs)
        finally:
            ws_server.serve = original  # type: ignore[misc]
    if not installed:
        server.stop()
        raise RuntimeError(f"viser {viser.__version__} no longer starts its websocket server through "
                           "websockets.asyncio.server.serve: the Origin check could not be installed")
    return server


def host_warning(host: str, port: int) -> str | None:
    """The warning for a bind address other machines can reach (None for loopback)."""
    try:
        loopback = ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        loopback = host.lower() in LOOPBACK_NAMES
    if loopback:
        return None
    return (f"navviz: warning: --host {host} is not a loopback address: anyone who can reach this machine on "
            f"port {port} can open the tool, read every session under the sessions folder and save alignments "
            "(there is no login). Bind 127.0.0.1 and use an SSH tunnel, or a reverse proxy with authentication "
            "and --allow-origin.")
