"""Closed-loop step time: this tree against a baseline git revision, in the same run.

    .venv/bin/python bench/bench_drive.py [--baseline REF] [--model rand_navi] [--steps 60] [--rounds 2]

Each round runs a short closed loop (``navviz.drive.loop.ClosedLoop``, the world built
outside the timing) once with the code of ``--baseline`` (extracted with ``git archive``
into a temporary folder) and once with this tree, alternating, in child processes with one
torch thread; prints the median CPU milliseconds per control step (sense + localize +
decide + control) of each, the ratio (this tree / baseline) and the load average.
Without ``--baseline`` only this tree is timed.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def child(model: str, steps: int) -> None:
    """Time ``steps`` control steps of one run; prints JSON (per-step CPU ms)."""
    import time

    import torch

    from navviz.drive.config import DriveConfig
    from navviz.drive.loop import ClosedLoop

    torch.set_num_threads(1)
    cfg = DriveConfig(world_seed=8, route="0,0;0,1;1,1", model=model, image_hw=(128, 264), laser_azimuth_steps=900,
                      rate_hz=5.0, max_s=steps / 5.0 + 5.0, gps_bias_m=2.5)
    loop = ClosedLoop(cfg)
    cpu = []
    for i in range(steps):
        t0 = time.process_time()
        loop.step(i, None)
        cpu.append(1e3 * (time.process_time() - t0))
    print(json.dumps({"cpu_ms": cpu}))


def run_child(tree: Path, model: str, steps: int) -> np.ndarray:
    # one thread everywhere: numba's parallel renderer otherwise resets OpenMP to every core, and
    # torch then runs each forward on two spin-waiting threads (~7x its CPU time on a loaded machine)
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", "--model", model,
                          "--steps", str(steps)], env=env, cwd=tree, capture_output=True, text=True, check=True)
    return np.asarray(json.loads(out.stdout.strip().splitlines()[-1])["cpu_ms"])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=None, help="git revision to compare with (e.g. HEAD~1)")
    ap.add_argument("--model", default="rand_navi")
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child(a.model, a.steps)
        return 0
    trees = {"this tree": ROOT}
    with tempfile.TemporaryDirectory() as tmp:
        if a.baseline:
            base = Path(tmp) / "baseline"
            base.mkdir()
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", a.baseline, "navviz"], check=True,
                                     capture_output=True).stdout
            subprocess.run(["tar", "-x", "-C", str(base)], input=archive, check=True)
            weights = base / "navviz" / "weights"  # the archive holds the weights as tracked; use this tree's
            subprocess.run(["rm", "-rf", str(weights)], check=True)
            weights.symlink_to(ROOT / "navviz" / "weights")
            trees = {f"baseline {a.baseline}": base, **trees}
        got: dict[str, list[np.ndarray]] = {k: [] for k in trees}
        for r in range(a.rounds):
            for name, tree in trees.items():
                got[name].append(run_child(tree, a.model, a.steps))
                print(f"round {r + 1} {name}: median {np.median(got[name][-1][1:]):.0f} ms/step", flush=True)
    load = os.getloadavg()
    med = {k: float(np.median(np.concatenate([x[1:] for x in v]))) for k, v in got.items()}  # the first step warms up
    print(f"closed-loop step, {a.model}, 128x264 camera, 900-column laser, CPU ms per step (median of "
          f"{a.rounds} x {a.steps - 1} steps); load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}")
    for k, v in med.items():
        print(f"  {k}: {v:.1f} ms")
    if len(med) == 2:
        base_ms, this_ms = med.values()
        print(f"  ratio this tree / baseline: {this_ms / base_ms:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
