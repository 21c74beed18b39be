"""``navviz export-rrd`` takes rerun's standard script options (``rr.script_add_args``):
``--save`` a file, ``--connect`` / ``--url`` into a running viewer, ``--serve`` its own."""

from __future__ import annotations

from pathlib import Path

import pytest
from factories import require_tool
from test_live import _late_client_rows

from navviz.cli import main
from navviz.log import streams as S
from navviz.log.live import LiveViewer, rerun_binary
from navviz.log.readback import read_rrd


def test_save_writes_the_file(tiny_session: Path, tmp_path: Path, capsys) -> None:  # noqa: ANN001
    out = tmp_path / "drive.rrd"
    assert main(["export-rrd", str(tiny_session), "--save", str(out), "--sensors-only", "--frames", "0:4"]) == 0
    assert "wrote 4 frames" in capsys.readouterr().out
    assert S.CAMERA_IMAGE in read_rrd(out).rows


@pytest.mark.filterwarnings("ignore::Warning")
def test_connect_url_streams_into_a_running_viewer(tiny_session: Path, tmp_path: Path, capsys) -> None:  # noqa: ANN001
    require_tool(str(rerun_binary()))
    with LiveViewer.start() as viewer:  # a viewer that was already running (or behind an SSH tunnel)
        assert main(["export-rrd", str(tiny_session), "--connect", "--url", viewer.grpc_url, "--sensors-only",
                     "--frames", "0:4"]) == 0
        assert viewer.grpc_url in capsys.readouterr().out
        rows = _late_client_rows(viewer, tmp_path, S.CAMERA_IMAGE, timeout_s=120.0)
    assert rows[S.CAMERA_IMAGE].get("frame", 0) == 4, rows[S.CAMERA_IMAGE]


def test_the_rerun_options_are_reruns_own() -> None:
    """export-rrd declares rerun's script options itself (no rerun import to build the CLI):
    the same option strings, destinations, actions and defaults as ``rr.script_add_args``."""
    import argparse

    import rerun as rr

    from navviz.commands.log_cmds import _rerun_script_args

    ours, theirs = argparse.ArgumentParser(), argparse.ArgumentParser()
    _rerun_script_args(ours.add_argument_group("rerun"))
    rr.script_add_args(theirs)

    def shape(p: argparse.ArgumentParser) -> set[tuple]:
        return {(tuple(a.option_strings), a.dest, type(a).__name__, a.default, a.type) for a in p._actions
                if a.dest != "help"}

    assert shape(ours) == shape(theirs)


@pytest.mark.parametrize("argv, why", [
    ([], "give --save FILE"),
    (["--stdout"], "--stdout is not supported"),
    (["--save", "a.rrd", "--out", "b.rrd"], "two files"),
    (["--serve", "--save", "a.rrd"], "without --save"),
    (["--connect", "--url", "http://x:1"], "expected rerun+http"),
])
def test_bad_combinations_say_what_to_give(tiny_session: Path, capsys, argv: list, why: str) -> None:  # noqa: ANN001
    assert main(["export-rrd", str(tiny_session), *argv]) == 1
    assert why in capsys.readouterr().err
