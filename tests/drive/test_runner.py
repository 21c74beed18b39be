"""Many runs at once: worker processes and a two-worker local Dask cluster give the rows a
single process gives, in the order of the jobs."""

from __future__ import annotations

import pytest
from drive_configs import tiny

from navviz.drive import DriveError
from navviz.drive.runner import Job, run_job, run_many

JOBS = [Job(tiny(model="oracle", max_s=1.0, cars=1, pedestrians=2, crossers=0)), Job(tiny(model="nope", max_s=1.0))]


@pytest.fixture(scope="module")
def serial() -> list[dict]:
    return [run_job(j) for j in JOBS]


def _key(rows: list[dict]) -> list[tuple]:
    return [(r["config"]["model"], r["status"], None if r["score"] is None else tuple(sorted(r["score"].items())))
            for r in rows]


def test_a_failing_run_is_a_row_not_a_lost_batch(serial) -> None:
    assert serial[1]["status"].startswith("error: DriveError") and serial[1]["score"] is None
    assert serial[0]["status"] == "timeout" and serial[0]["score"]["driven_km"] > 0


def test_processes_match_one_process(serial) -> None:
    seen = []
    rows = run_many(JOBS, workers=2, engine="process", on_result=seen.append)
    assert _key(rows) == _key(serial)
    assert len(seen) == len(JOBS)


def test_dask_local_cluster_matches_one_process(serial) -> None:
    rows = run_many(JOBS, workers=2, engine="dask")
    assert _key(rows) == _key(serial)


def test_unknown_engine() -> None:
    with pytest.raises(DriveError, match="engine"):
        run_many(JOBS, engine="spark")
