"""Run ``navviz`` commands as real processes (through ``forkserver.py``) and classify each
outcome: a clean exit (0, or 1/2 with a message), a Python traceback, or a hang."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
FORKSERVER = Path(__file__).with_name("forkserver.py")


@dataclass(frozen=True)
class Outcome:
    """One command's result: exit code, whether it was killed as hung, its output."""

    id: str
    argv: tuple[str, ...]
    rc: int
    hung: bool
    seconds: float
    stdout: str
    stderr: str
    killed: bool = False  # SIGKILLed at its kill point (``ForkServer.run(kill_when=...)``)

    @property
    def traceback(self) -> bool:
        return "Traceback (most recent call last)" in self.stderr or "Traceback (most recent call last)" in self.stdout

    @property
    def clean(self) -> bool:
        """Exit 0, or a non-zero exit with a message and no traceback."""
        return not self.hung and not self.traceback and self.rc in (0, 1, 2)

    def describe(self) -> str:
        tail = self.stderr.strip().splitlines()[-3:] if self.stderr.strip() else []
        kind = "HANG" if self.hung else ("TRACEBACK" if self.traceback else f"rc={self.rc}")
        return f"{self.id}: {kind} ({self.seconds:.1f} s) navviz {' '.join(self.argv)} :: {' | '.join(tail)}"


ENV = {**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1", "TQDM_DISABLE": "1"}


class ForkServer:
    """One fork server for commands run one after another (``run`` waits for each): a child
    starts in milliseconds instead of importing navviz afresh, and can be SIGKILLed at a point
    of its own progress (``kill_when``: see forkserver.py)."""

    def __init__(self, timeout_s: float = 300.0) -> None:
        self._proc = subprocess.Popen([sys.executable, str(FORKSERVER), "1", str(timeout_s)], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, text=True, env=ENV)
        self._n = 0

    def run(self, argv: list[str], cwd: Path, kill_when: dict | None = None) -> Outcome:
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._n += 1
        job = {"id": str(self._n), "argv": argv, "cwd": str(cwd), "kill_when": kill_when}
        self._proc.stdin.write(json.dumps(job) + "\n")
        self._proc.stdin.flush()
        line = self._proc.stdout.readline()
        if not line:
            raise RuntimeError(f"forkserver ended (rc {self._proc.wait()})")
        r = json.loads(line)
        return Outcome(r["id"], tuple(argv), r["rc"], r["hung"], r["seconds"], r["stdout"], r["stderr"], r["killed"])

    def close(self) -> None:
        if self._proc.stdin is not None:
            self._proc.stdin.close()
        self._proc.wait(timeout=60)


def run_cli_jobs(jobs: list[tuple[str, list[str]]], cwd: Path, parallel: int = 2,
                 timeout_s: float = 60.0) -> dict[str, Outcome]:
    """Run ``navviz ARGV`` for each ``(id, argv)`` in ``cwd``, ``parallel`` at a time."""
    lines = "".join(json.dumps({"id": i, "argv": a, "cwd": str(cwd)}) + "\n" for i, a in jobs)
    argv_of = dict(jobs)
    out = {}
    log = open(os.environ["NAVVIZ_MATRIX_LOG"], "a") if os.environ.get("NAVVIZ_MATRIX_LOG") else None  # noqa: SIM115
    with subprocess.Popen([sys.executable, str(FORKSERVER), str(parallel), str(timeout_s)], stdin=subprocess.PIPE,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV) as proc:
        proc.stdin.write(lines)
        proc.stdin.close()
        for line in proc.stdout:  # every job ends within timeout_s: the server kills it otherwise
            r = json.loads(line)
            o = Outcome(r["id"], tuple(argv_of[r["id"]]), r["rc"], r["hung"], r["seconds"], r["stdout"], r["stderr"], r["killed"])
            out[o.id] = o
            if log:
                print(("ok  " if o.clean else "BAD ") + o.describe()[:400], file=log, flush=True)
        err = proc.stderr.read()
    if proc.returncode != 0:
        raise RuntimeError(f"forkserver failed: {err[-2000:]}")
    return out
