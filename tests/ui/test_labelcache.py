"""The label worker: a label that fails is reported (in the page), not shown as "no label"."""

from __future__ import annotations

import threading
from pathlib import Path

from factories import write_tiny_session

from navviz.session import Session
from navviz.ui.labelcache import LabelCache
from navviz.ui.panels.views import metrics_markdown
from navviz.ui.pipeline import DriveContext, compute_frame
from navviz.ui.pipeline import Probe as PageProbe


def test_a_failed_label_is_reported_with_its_reason(tmp_path: Path) -> None:
    session = Session.open(write_tiny_session(tmp_path / "d", frames=12, h=64, w=96))
    ready = threading.Event()
    cache = LabelCache(session, lambda f: ready.set())
    try:
        bad = session.num_frames + 3  # no such frame: the label stage raises
        assert cache.get(bad) is None  # queued on the worker
        assert ready.wait(30)
        assert cache.get(bad) is None and cache.has(bad)
        msg = cache.error(bad)
        assert msg is not None and f"frame {bad}" in msg
        good = cache.compute_now(2)
        assert good is not None and cache.error(2) is None
        # the page shows the reason where the label metrics would be
        ctx = DriveContext.open(session)
        from dataclasses import replace

        res = replace(compute_frame(ctx, 2, PageProbe()), label_error=msg)
        assert msg in metrics_markdown(res)
        assert "No label metrics" not in metrics_markdown(compute_frame(ctx, 2, PageProbe(), good))
    finally:
        cache.stop()
