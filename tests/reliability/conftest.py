"""What the reliability tests share: one fork server and one base session for the whole run
(navviz imported once, the 20-frame drive written once)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from cli_runner import ForkServer
from corruptions import make_base


@pytest.fixture(scope="session")
def forkserver() -> Iterator[ForkServer]:
    """Runs the CLI commands as forked children (two at a time in batches)."""
    fs = ForkServer(parallel=2)
    yield fs
    fs.close()


@pytest.fixture(scope="session")
def base_session(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The uncorrupted 20-frame session with alignment revision 1 (tests copy it before writing)."""
    return make_base(tmp_path_factory.mktemp("base") / "base")

