"""One oracle run shared by the loop tests (the session it writes is read by several)."""

from __future__ import annotations

import pytest
from drive_configs import tiny


@pytest.fixture(scope="session")
def oracle_run(tmp_path_factory):
    from navviz.drive import run_drive

    out = tmp_path_factory.mktemp("drive") / "oracle"
    return run_drive(tiny(model="oracle"), out)
