"""A live Rerun viewer on this machine: the gRPC server plus the web viewer bundled in the wheel.

``LiveViewer.start()`` runs the ``rerun`` binary that ships in the rerun-sdk wheel as
``rerun --serve-web --bind 127.0.0.1 ...``: it binds both ports to localhost only (the SDK's
in-process web server binds every interface) and caps the server's replay buffer with
``--server-memory-limit`` (the oldest data is dropped beyond it; static data never is).
Log to it with ``new_recording(..., grpc_url=viewer.grpc_url)``; open ``viewer.web_url``.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from navviz.errors import NavvizError

HOST = "127.0.0.1"
DEFAULT_SERVER_MEMORY_LIMIT = "512MiB"
DEFAULT_CONNECT_URL = "rerun+http://127.0.0.1:9876/proxy"  # a native viewer's default (``rerun`` with no arguments)


def rerun_binary() -> Path:
    """The ``rerun`` executable of the installed rerun-sdk (``rerun_cli`` in the wheel)."""
    try:
        import rerun_cli

        exe = Path(rerun_cli.__file__).parent / "rerun"
        if exe.is_file():
            return exe
    except ImportError:
        pass
    found = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    if found is None:
        raise NavvizError("rerun: the rerun binary of rerun-sdk is not installed (pip install rerun-sdk)")
    return Path(found)


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


def _wait_listening(port: int, proc: subprocess.Popen, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise NavvizError(f"rerun viewer server exited with code {proc.returncode} (port {port} in use?)")
        try:
            with socket.create_connection((HOST, port), timeout=0.2):
                return
        except OSError:
            time.sleep(0.1)
    raise NavvizError(f"rerun viewer server did not listen on {HOST}:{port} within {timeout_s:.0f} s")


@dataclass
class LiveViewer:
    """A running ``rerun --serve-web`` process bound to 127.0.0.1 (stop it with ``close``)."""

    process: subprocess.Popen
    grpc_port: int
    web_port: int
    server_memory_limit: str
    log: IO[bytes]

    @property
    def grpc_url(self) -> str:
        return f"rerun+http://{HOST}:{self.grpc_port}/proxy"

    @property
    def web_url(self) -> str:
        return f"http://{HOST}:{self.web_port}/?url={urllib.parse.quote(self.grpc_url, safe='')}"

    @classmethod
    def start(cls, grpc_port: int | None = None, web_port: int | None = None,
              server_memory_limit: str = DEFAULT_SERVER_MEMORY_LIMIT, timeout_s: float = 20.0) -> LiveViewer:
        """Start the server + web viewer on localhost (free ports unless given)."""
        gp, wp = grpc_port or free_port(), web_port or free_port()
        cmd = [str(rerun_binary()), "--serve-web", "--bind", HOST, "--port", str(gp), "--web-viewer-port", str(wp),
               "--server-memory-limit", server_memory_limit, "--hide-welcome-screen"]
        env = {**os.environ, "RERUN_ANALYTICS": "0"}
        log = tempfile.TemporaryFile()  # the server's own log; a file, so it never blocks on a full pipe
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT, env=env)
        viewer = cls(proc, gp, wp, server_memory_limit, log)
        try:
            _wait_listening(gp, proc, timeout_s)
            _wait_listening(wp, proc, timeout_s)
        except NavvizError as exc:
            tail = viewer.log_tail()
            viewer.close()
            raise NavvizError(f"{exc}; server log: {tail}") from None
        return viewer

    def alive(self) -> bool:
        return self.process.poll() is None

    def close(self) -> None:
        """Stop the server process (its replay buffer goes with it)."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.log.close()

    def log_tail(self, n_bytes: int = 600) -> str:
        """The last bytes of the server's log (for error messages)."""
        self.log.flush()
        self.log.seek(max(0, self.log.seek(0, 2) - n_bytes))
        return self.log.read().decode(errors="replace").strip()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
