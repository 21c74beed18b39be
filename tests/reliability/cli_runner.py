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


def run_cli_jobs(jobs: list[tuple[str, list[str]]], cwd: Path, parallel: int = 2,
                 timeout_s: float = 60.0) -> dict[str, Outcome]:
    """Run ``navviz ARGV`` for each ``(id, argv)`` in ``cwd``, ``parallel`` at a time."""
    lines = "".join(json.dumps({"id": i, "argv": a, "cwd": str(cwd)}) + "\n" for i, a in jobs)
    env = {**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1", "TQDM_DISABLE": "1"}
    budget = timeout_s * (len(jobs) / parallel + 2) + 60
    proc = subprocess.run([sys.executable, str(FORKSERVER), str(parallel), str(timeout_s)], input=lines,
                          capture_output=True, text=True, env=env, timeout=budget)
    if proc.returncode != 0:
        raise RuntimeError(f"forkserver failed: {proc.stderr[-2000:]}")
    argv_of = dict(jobs)
    out = {}
    for line in proc.stdout.splitlines():
        r = json.loads(line)
        out[r["id"]] = Outcome(r["id"], tuple(argv_of[r["id"]]), r["rc"], r["hung"], r["seconds"],
                               r["stdout"], r["stderr"])
    return out
