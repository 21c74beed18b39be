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
    """A fork server (forkserver.py) kept for many commands: a child starts in milliseconds
    instead of importing navviz afresh; ``run_all`` runs a batch ``parallel`` at a time, ``run``
    one command, which can be SIGKILLed at a point of its own progress (``kill_when``)."""

    def __init__(self, parallel: int = 2) -> None:
        self._proc = subprocess.Popen([sys.executable, str(FORKSERVER), str(parallel), "600"], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, text=True, env=ENV)
        self._n = 0
        self._log = os.environ.get("NAVVIZ_MATRIX_LOG")

    def run_all(self, jobs: list[tuple[str, list[str]]], cwd: Path, timeout_s: float = 60.0,
                kill_when: dict | None = None) -> dict[str, Outcome]:
        """Run ``navviz ARGV`` for each ``(id, argv)`` in ``cwd``; a run past ``timeout_s`` is a hang."""
        assert self._proc.stdin is not None and self._proc.stdout is not None
        argv_of = {}
        for i, argv in jobs:
            self._n += 1
            key = f"{self._n}:{i}"
            argv_of[key] = (i, argv)
            job = {"id": key, "argv": argv, "cwd": str(cwd), "timeout_s": timeout_s, "kill_when": kill_when}
            self._proc.stdin.write(json.dumps(job) + "\n")
        self._proc.stdin.flush()
        out: dict[str, Outcome] = {}
        while len(out) < len(jobs):  # every job ends within timeout_s: the server kills it otherwise
            line = self._proc.stdout.readline()
            if not line:
                raise RuntimeError(f"forkserver ended (rc {self._proc.wait()})")
            r = json.loads(line)
            i, argv = argv_of[r["id"]]
            o = Outcome(i, tuple(argv), r["rc"], r["hung"], r["seconds"], r["stdout"], r["stderr"], r["killed"])
            out[i] = o
            if self._log:
                with open(self._log, "a") as log:
                    print(("ok  " if o.clean else "BAD ") + o.describe()[:400], file=log)
        return out

    def run(self, argv: list[str], cwd: Path, kill_when: dict | None = None, timeout_s: float = 300.0) -> Outcome:
        return self.run_all([("run", argv)], cwd, timeout_s, kill_when)["run"]

    def close(self) -> None:
        if self._proc.stdin is not None:
            self._proc.stdin.close()
        self._proc.wait(timeout=60)
