"""Run many ``navviz`` CLI invocations as real processes, fast: a fresh interpreter imports
navviz once, then forks one child per command (stdout/stderr to files, a hard timeout, SIGKILL
on a hang) and reports ``{"rc", "hung", "seconds", "stdout", "stderr"}`` per job as JSON lines.

Started by ``tests/reliability/cli_runner.py`` as ``python forkserver.py PARALLEL TIMEOUT_S`` with
one JSON job per stdin line (``{"id", "argv", "cwd"}``). The parent imports neither torch nor
rerun, so a child that needs them starts them fresh; OMP_NUM_THREADS=1 gives each child one
intra-op thread (jobs run side by side on a 2-core machine).
"""

from __future__ import annotations

import json
import os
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


def _collect(job: dict, pid: int, t0: float, hung: bool, status: int, tmp: str) -> dict:
    def read(name: str) -> str:
        with open(os.path.join(tmp, f"{job['file']}.{name}"), errors="replace") as f:
            return f.read()[-20000:]
    rc = os.waitstatus_to_exitcode(status) if not hung else -9
    return {"id": job["id"], "rc": rc, "hung": hung, "seconds": round(time.monotonic() - t0, 3),
            "stdout": read("out"), "stderr": read("err")}


def serve(parallel: int, timeout_s: float) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import navviz.cli  # noqa: F401  - import once, every child inherits it. Not torch (a forked child
    # inherits its OpenMP pool: inference ran ~6x slower) and not rerun (its import starts threads).

    jobs = [json.loads(line) for line in sys.stdin if line.strip()]
    running: dict[int, tuple[dict, float]] = {}
    with tempfile.TemporaryDirectory(prefix="navviz-fork-") as tmp:
        while jobs or running:
            while jobs and len(running) < parallel:
                job = jobs.pop(0)
                job["file"] = f"job{len(jobs)}"
                out, err = (os.path.join(tmp, f"{job['file']}.{k}") for k in ("out", "err"))
                pid = os.fork()
                if pid == 0:
                    _child(job["argv"], job["cwd"], out, err)
                running[pid] = (job, time.monotonic())
            time.sleep(0.01)
            for pid, (job, t0) in list(running.items()):
                done, status = os.waitpid(pid, os.WNOHANG)
                hung = not done and time.monotonic() - t0 > timeout_s
                if hung:
                    os.kill(pid, signal.SIGKILL)
                    _, status = os.waitpid(pid, 0)
                if done or hung:
                    del running[pid]
                    print(json.dumps(_collect(job, pid, t0, hung, status, tmp)), flush=True)


if __name__ == "__main__":
    serve(int(sys.argv[1]), float(sys.argv[2]))
