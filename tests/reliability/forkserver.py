"""Run many ``navviz`` CLI invocations as real processes, fast: a fresh interpreter imports
navviz once, then forks one child per command (stdout/stderr to files, a hard timeout, SIGKILL
on a hang) and reports ``{"rc", "hung", "killed", "seconds", "stdout", "stderr"}`` per job as
JSON lines.

Started by ``tests/reliability/cli_runner.py`` as ``python forkserver.py PARALLEL TIMEOUT_S`` with
one JSON job per stdin line (``{"id", "argv", "cwd"}``, optionally ``"timeout_s"``, and ``"kill_when": {"glob": G,
"count": N, "min_bytes": B}``: SIGKILL the child as soon as N paths match the glob G under cwd and
the largest is at least B bytes, a kill at a measured point of its progress). Jobs are started
as their lines arrive, so a caller can send one, read its result, and send the next. The parent
imports navviz, torch and rerun but runs no torch op (no OpenMP pool to inherit) and logs nothing
(rerun's import starts 4 idle threads, which a child does not get: every command, export-rrd's
recordings included, ran clean without them: 324 matrix runs, the kill tests' complete .rrd
files); OMP_NUM_THREADS=1 gives each child one intra-op thread (jobs run side by side on a
2-core machine).
"""

from __future__ import annotations

import glob
import json
import os
import select
import signal
import sys
import tempfile
import time
import traceback


def _child(argv: list[str], cwd: str, out: str, err: str) -> None:
    fd_in = os.open(os.devnull, os.O_RDONLY)
    fd_out = os.open(out, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    fd_err = os.open(err, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    os.dup2(fd_in, 0)
    os.dup2(fd_out, 1)
    os.dup2(fd_err, 2)
    os.chdir(cwd)
    rc = 1
    try:
        from navviz.cli import main  # (no torch.set_num_threads here: after a fork it took 27 s)

        rc = int(main(argv) or 0)
    except SystemExit as exc:  # argparse errors exit 2, as the console script would
        rc = exc.code if isinstance(exc.code, int) else 1
    except BaseException:  # noqa: BLE001 - what the console script would print
        traceback.print_exc()
        rc = 1
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(rc)


def _collect(job: dict, t0: float, hung: bool, killed: bool, status: int, tmp: str) -> dict:
    def read(name: str) -> str:
        with open(os.path.join(tmp, f"{job['file']}.{name}"), errors="replace") as f:
            return f.read()[-20000:]
    rc = os.waitstatus_to_exitcode(status) if not (hung or killed) else -9
    return {"id": job["id"], "rc": rc, "hung": hung, "killed": killed, "seconds": round(time.monotonic() - t0, 3),
            "stdout": read("out"), "stderr": read("err")}


def _kill_point_reached(job: dict) -> bool:
    """The job's ``kill_when`` holds: enough paths match its glob, the largest big enough."""
    cond = job.get("kill_when")
    if not cond:
        return False
    sizes = []
    for p in glob.glob(os.path.join(job["cwd"], cond["glob"]), include_hidden=True):
        try:
            sizes.append(os.stat(p).st_size)
        except OSError:  # renamed or removed meanwhile
            pass
    return len(sizes) >= cond.get("count", 1) and max(sizes, default=-1) >= cond.get("min_bytes", 0)


def serve(parallel: int, timeout_s: float) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    # import once, every child inherits it: every child builds the CLI parser, which imports rerun
    # (0.6 s on a quiet machine, ~5 s at load 15, x 324 matrix runs); see the docstring
    import rerun  # noqa: F401
    import torch  # noqa: F401

    import navviz.cli  # noqa: F401

    fd = sys.stdin.fileno()
    jobs: list[dict] = []
    running: dict[int, tuple[dict, float]] = {}
    stdin_open, n, pending = True, 0, b""
    with tempfile.TemporaryDirectory(prefix="navviz-fork-") as tmp:
        while stdin_open or jobs or running:
            if stdin_open and select.select([fd], [], [], 0 if (jobs or running) else None)[0]:
                chunk = os.read(fd, 1 << 16)
                stdin_open = bool(chunk)
                *lines, pending = (pending + chunk).split(b"\n")
                jobs += [json.loads(line) for line in lines if line.strip()]
            while jobs and len(running) < parallel:
                job = jobs.pop(0)
                job["file"], n = f"job{n}", n + 1
                out, err = (os.path.join(tmp, f"{job['file']}.{k}") for k in ("out", "err"))
                pid = os.fork()
                if pid == 0:
                    _child(job["argv"], job["cwd"], out, err)
                running[pid] = (job, time.monotonic())
            time.sleep(0.005)
            for pid, (job, t0) in list(running.items()):
                done, status = os.waitpid(pid, os.WNOHANG)
                hung = not done and time.monotonic() - t0 > job.get("timeout_s", timeout_s)
                killed = not done and not hung and _kill_point_reached(job)
                if hung or killed:
                    os.kill(pid, signal.SIGKILL)
                    _, status = os.waitpid(pid, 0)
                if done or hung or killed:
                    del running[pid]
                    print(json.dumps(_collect(job, t0, hung, killed, status, tmp)), flush=True)


if __name__ == "__main__":
    serve(int(sys.argv[1]), float(sys.argv[2]))
