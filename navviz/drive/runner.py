"""Many closed-loop runs at once: processes on one machine (``multiprocessing``), or the
workers of a Dask cluster with one switch (``engine="dask"``: a local cluster of ``jobs``
worker processes, or an existing scheduler at ``address``).

Each job is a ``DriveConfig`` and an optional session folder; a run that fails is a row with
its error status, never a lost batch.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from navviz.drive.config import DriveConfig, DriveError

ENGINES = ("process", "dask")


@dataclass(frozen=True)
class Job:
    """One run: its config and where to write its session (None: not written)."""

    config: DriveConfig
    out: str | None = None


def run_job(job: Job) -> dict:
    """One run's summary (``DriveResult.summary()``); an exception becomes an error row."""
    from navviz.drive.loop import run_drive

    t0 = time.perf_counter()
    try:
        return run_drive(job.config, job.out, overwrite=True).summary()
    except Exception as exc:  # a row that says what failed; the batch goes on
        return {"config": job.config.to_dict(), "status": f"error: {type(exc).__name__}: {exc}", "partial": True,
                "score": None, "events": [], "wall_s": time.perf_counter() - t0}


def run_many(jobs: Sequence[Job], workers: int = 2, engine: str = "process", address: str | None = None,
             on_result: Callable[[dict], None] | None = None) -> list[dict]:
    """Every job's summary, in the order of ``jobs``; ``on_result`` sees each as it finishes."""
    if engine not in ENGINES:
        raise DriveError(f"engine: expected one of {ENGINES}, got {engine!r}")
    if workers < 1:
        raise DriveError(f"workers: need at least 1, got {workers}")
    if engine == "dask":
        return _run_dask(jobs, workers, address, on_result)
    if workers == 1:
        out = []
        for j in jobs:
            out.append(run_job(j))
            if on_result:
                on_result(out[-1])
        return out
    results: list[dict | None] = [None] * len(jobs)
    with mp.get_context("spawn").Pool(workers, maxtasksperchild=4) as pool:
        for k, res in pool.imap_unordered(_indexed, list(enumerate(jobs))):
            results[k] = res
            if on_result:
                on_result(res)
    return [r for r in results if r is not None]


def _indexed(item: tuple[int, Job]) -> tuple[int, dict]:
    return item[0], run_job(item[1])


def _run_dask(jobs: Sequence[Job], workers: int, address: str | None,
              on_result: Callable[[dict], None] | None) -> list[dict]:
    """The same jobs on Dask: ``address`` of a running scheduler, else a local cluster."""
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError as exc:
        raise DriveError("engine dask: install dask[distributed] (pip install 'dask[distributed]')") from exc
    cluster = None
    if address is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
    client = Client(cluster if cluster is not None else address)
    try:
        futures = client.map(run_job, list(jobs), pure=False)
        index = {f.key: k for k, f in enumerate(futures)}
        results: list[dict | None] = [None] * len(jobs)
        for fut in as_completed(futures):
            res = fut.result()
            results[index[fut.key]] = res
            if on_result:
                on_result(res)
        return [r for r in results if r is not None]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def session_name(cfg: DriveConfig) -> str:
    """A folder name that says which run it is."""
    route = cfg.route.replace(";", "_").replace(",", "")
    return f"drive_w{cfg.world_seed}_{route}_{cfg.model}_{cfg.localization}_b{cfg.gps_bias_m:g}_s{cfg.seed}"


def jobs_for(configs: Sequence[DriveConfig], sessions_root: Path | None) -> list[Job]:
    """Jobs for configs, each with its session folder under ``sessions_root`` (None: no sessions)."""
    return [Job(c, None if sessions_root is None else str(Path(sessions_root) / session_name(c))) for c in configs]
