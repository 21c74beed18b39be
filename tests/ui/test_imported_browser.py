"""The web tool opens an imported session (a drive that went through a ROS 1 bag) in a real
browser, and its alignment editor says when the saved alignment is stale."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from bagfactory import BagSpec, write_bag
from factories import write_tiny_session
from uihelpers import browser, free_port, open_page  # noqa: F401

from navviz.cli import main
from navviz.maps.geodesy import LocalFrame
from navviz.session import Session
from navviz.ui.app import App, build_app

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def imported_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("imp")
    src = write_tiny_session(tmp / "src", frames=30, h=120, w=240)
    bag = write_bag(src, tmp / "bag", BagSpec(fmt="ros1"))
    root = tmp / "sessions"
    assert main(["import", "rosbag", str(bag), "--out", str(root / "drive"), "--origin", "30.0,120.0"]) == 0
    assert main(["align", str(root / "drive")]) == 0
    s = Session.open(root / "drive")
    xy = np.stack([np.linspace(-5, 20, 12), np.full(12, 1.5)], 1)
    route = tmp / "route.geojson"
    route.write_text(json.dumps({"type": "LineString",
                                 "coordinates": LocalFrame(*s.manifest.georef.origin_lat_lon).to_lat_lon(xy)[:, ::-1].tolist()}))
    assert main(["route", str(root / "drive"), "--from", str(route)]) == 0  # marks the alignment stale
    return root


@pytest.fixture(scope="module")
def imported_app(imported_root: Path) -> Iterator[App]:
    a = build_app(imported_root, "drive", port=free_port())
    yield a
    a.stop()


def test_imported_session_opens_and_says_stale(imported_app, browser) -> None:  # noqa: F811
    pg, page = open_page(browser, imported_app)
    t0 = time.time()
    while pg.evaluate("() => [...document.images].filter(i => i.naturalWidth === 240).length") < 1:
        assert time.time() - t0 < 60, "the camera image of the imported drive never arrived"
        time.sleep(0.05)
    assert page.last_result is not None and page.last_result.frame == 0
    pg.get_by_text("Stale:", exact=False).first.wait_for()
    assert pg.get_by_text("route replaced", exact=False).count() >= 1
    assert pg.get_by_text("route.geojson", exact=False).count() >= 1
    pg.close()
