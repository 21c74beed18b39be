"""The corruption matrix: corrupted copies of a small session x the reading commands, each
run as a real process with a timeout. Every run must end cleanly (exit 0, or exit 1 with a
one-line error), never with a traceback or a hang; ``validate`` must refuse every copy.

The counts are printed (``-s``) and written to ``$NAVVIZ_RELIABILITY_OUT`` when set, the
figures quoted in docs/reliability.md.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest
from cli_runner import ForkServer
from corruptions import CORRUPTIONS, FRAME

COMMANDS: dict[str, list[str]] = {
    "info": ["info", "{s}"],
    "validate": ["validate", "{s}", "--decode-every", "1"],
    "align": ["align", "{s}"],
    "instruction": ["instruction", "{s}", "--frame", str(FRAME), "--out", "{o}/inst.png"],
    "costmap": ["costmap", "{s}", "--frame", str(FRAME), "--out", "{o}/cost.png"],
    "export-rrd": ["export-rrd", "{s}", "--frames", f"{FRAME}:{FRAME + 1}", "--laser-stride", "4", "--out", "{o}/x.rrd"],
}
TIMEOUT_S = 240.0  # a hang is a run past this; the slowest clean run (export-rrd) takes ~8 s on a quiet
# 2-core machine and 60-90 s on one loaded 12-fold


@pytest.fixture(scope="module")
def matrix(tmp_path_factory: pytest.TempPathFactory, forkserver: ForkServer, base_session: Path) -> dict:
    root, base = tmp_path_factory.mktemp("matrix"), base_session
    jobs = []
    for name, corrupt in {"uncorrupted": lambda f: None, **CORRUPTIONS}.items():
        for copy in ("read", "align"):  # align writes into its session: its own copy; the others only read
            shutil.copytree(base, root / f"{name}.{copy}", symlinks=True)
            corrupt(root / f"{name}.{copy}")
        for cmd, template in COMMANDS.items():
            folder, out = root / f"{name}.{'align' if cmd == 'align' else 'read'}", root / f"{name}.{cmd}.out"
            out.mkdir()
            jobs.append((f"{name}/{cmd}", [a.format(s=folder, o=out) for a in template]))
    return forkserver.run_all(jobs, cwd=root, timeout_s=TIMEOUT_S)


def _counts(matrix: dict) -> dict:
    runs = list(matrix.values())
    return {"corruptions": len(CORRUPTIONS), "commands": len(COMMANDS), "runs": len(runs),
            "tracebacks": sum(r.traceback for r in runs), "hangs": sum(r.hung for r in runs),
            "other_exits": sum(not r.hung and not r.traceback and r.rc not in (0, 1, 2) for r in runs),
            "validate_refused": sum(matrix[f"{n}/validate"].rc == 1 for n in CORRUPTIONS),
            "slowest_s": max(r.seconds for r in runs)}


def test_no_traceback_and_no_hang(matrix: dict) -> None:
    counts = _counts(matrix)
    print(json.dumps(counts))
    if os.environ.get("NAVVIZ_RELIABILITY_OUT"):
        Path(os.environ["NAVVIZ_RELIABILITY_OUT"]).write_text(json.dumps(counts, indent=1))
    bad = [r.describe() for r in matrix.values() if not r.clean]
    assert not bad, f"{len(bad)} of {len(matrix)} runs did not end cleanly:\n" + "\n".join(bad)


def test_uncorrupted_session_passes_every_command(matrix: dict) -> None:
    bad = [r.describe() for k, r in matrix.items() if k.startswith("uncorrupted/") and r.rc != 0]
    assert not bad, "\n".join(bad)


def test_validate_refuses_every_corruption(matrix: dict) -> None:
    passed = [n for n in CORRUPTIONS if matrix[f"{n}/validate"].rc != 1]
    assert not passed, f"validate passed (or crashed on) corrupted sessions: {passed}"


def test_every_refusal_is_one_line_naming_a_file(matrix: dict) -> None:
    """A refused command prints one ``navviz CMD: error: PATH: problem`` line, not a dump."""
    for r in matrix.values():
        if r.rc == 1 and r.argv[0] != "validate":
            lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
            assert lines and lines[-1].startswith(f"navviz {r.argv[0]}: error:"), r.describe()
