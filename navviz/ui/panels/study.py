"""The Study tab: the drive's junctions and the current model's worst and missed frames, a
click away; metric curves over the drive (viser's uPlot) with the current frame marked; and
downloads of the alignment, the route and the last recording.

The scan ("Scan the drive") computes the metrics of the current probe on up to 120 frames
of the drive on a background thread (``navviz.ui.study.DriveScan``); the lists and the plot
fill in as it goes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from navviz.ui import study
from navviz.ui.panels.common import from_user
from navviz.ui.state import AppState

CHOOSE = "(choose to go there)"
PLOT_SERIES = (("IOU %", "#2ca02c"), ("cover_rate %", "#1f77b4"))


@dataclass
class Handles:
    junctions: Any
    scan: Any
    progress: Any
    worst: Any
    missed: Any
    plot: Any
    downloads: Any
    by_label: dict[str, dict[str, int]] = field(default_factory=dict)  # dropdown -> label -> frame
    scanner: Any = None
    shown: tuple = ()  # what the junction list / plot last showed


def _goto(state: AppState, h: Handles, which: str, dropdown: Any) -> None:
    frame = h.by_label.get(which, {}).get(dropdown.value)
    if frame is not None:
        state.set(frame=frame, playing=False)


def build(client: Any, panel: Any, state: AppState, start_scan: Callable[[], None],
          download: Callable[[str], None]) -> Handles:
    gui = client.gui
    with panel.add_tab("Study"):
        gui.add_markdown("**Junctions** (route turns; simulator truth when the drive has it)")
        junc = gui.add_dropdown("Junction", (CHOOSE,), initial_value=CHOOSE)
        scan = gui.add_button("Scan the drive (current probe)", hint="metrics on up to 120 frames, in the background")
        progress = gui.add_markdown("")
        worst = gui.add_dropdown("Worst IOU", (CHOOSE,), initial_value=CHOOSE)
        missed = gui.add_dropdown("Missed", (CHOOSE,), initial_value=CHOOSE,
                                  hint=f"cover_rate < {study.MISSED_COVER_RATE:.0%}: the path goes elsewhere")
        plot = gui.add_uplot(_plot_data(None, 0), _plot_series(), title="Metrics over the drive (| = this frame)",
                             scales={"x": {"time": False}, "y": {"range": (0.0, 100.0)}}, aspect=2.0)
        with gui.add_folder("Downloads", expand_by_default=True):
            buttons = {k: gui.add_button(label) for k, label in (("alignment", "alignment.json"),
                                                                   ("route", "route (route/route.json)"),
                                                                   ("recording", "last recording (.rrd)"))}
        downloads = gui.add_markdown("")
    h = Handles(junc, scan, progress, worst, missed, plot, downloads)
    junc.on_update(from_user(lambda _: _goto(state, h, "junctions", junc)))
    worst.on_update(from_user(lambda _: _goto(state, h, "worst", worst)))
    missed.on_update(from_user(lambda _: _goto(state, h, "missed", missed)))
    scan.on_click(lambda _: start_scan())
    for key, b in buttons.items():
        b.on_click(lambda _, key=key: download(key))
    return h


def _plot_series() -> tuple[dict, ...]:
    return ({"label": "frame"}, *({"label": lab, "stroke": col, "width": 2, "spanGaps": True} for lab, col in PLOT_SERIES),
            {"label": "this frame", "stroke": "#d62728", "width": 2, "spanGaps": False, "points": {"show": False}})


def _plot_data(scan: study.ScanResult | None, frame: int) -> tuple[np.ndarray, ...]:
    """(x, IOU %, cover_rate %, marker): the scanned frames and, twice at the current frame,
    NaN for the metrics and 0 / 100 for the marker: a vertical line at the frame."""
    if scan is None or not len(scan.frames):
        x = np.array([float(frame), float(frame)])
        return x, np.full(2, np.nan), np.full(2, np.nan), np.array([0.0, 100.0])
    x = np.r_[scan.frames.astype(np.float64), [frame, frame]]
    iou = np.r_[100.0 * scan.metrics["iou"], [np.nan, np.nan]]
    cover = np.r_[100.0 * scan.metrics["cover_rate"], [np.nan, np.nan]]
    mark = np.r_[np.full(len(scan.frames), np.nan), [0.0, 100.0]]
    order = np.argsort(x, kind="stable")
    return x[order], iou[order], cover[order], mark[order]


def _options(h: Handles, which: str, items: list[tuple[str, int]], dropdown: Any) -> None:
    h.by_label[which] = dict(items)
    opts = (CHOOSE, *h.by_label[which])
    if tuple(dropdown.options) != opts:
        dropdown.options = opts
        dropdown.value = CHOOSE


def update(h: Handles, state: AppState, junctions: list[study.Junction]) -> None:
    """The junction list, the scan's lists and progress, the plot at the current frame."""
    ctx = state.ctx
    if ctx is None:
        return
    _options(h, "junctions", [(j.label, j.frame) for j in junctions], h.junctions)
    scan = h.scanner.result() if h.scanner is not None else None
    key = (ctx.serial, state.frame, None if scan is None else (id(h.scanner), len(scan.frames)))
    if key == h.shown or state.playing:  # (the plot follows when paused: playback stays light)
        return
    h.shown = key
    if scan is not None:
        _options(h, "worst", [(f"frame {f} · IOU {100 * v:.0f} %", f) for f, v in scan.worst(12)], h.worst)
        _options(h, "missed", [(f"frame {f} · cover {100 * v:.0f} %", f) for f, v in scan.missed()[:40]], h.missed)
        sc = h.scanner
        done = f"{sc.done} / {len(sc.frames)} frames" + ("" if sc.done < len(sc.frames) else " (done)")
        h.progress.content = (f"scanned {done} · variant **{scan.probe.variant}**, instruction {scan.probe.source}"
                              + (f" · last error: {sc.error}" if sc.error else ""))
    h.plot.data = _plot_data(scan, state.frame)


def stop(h: Handles) -> None:
    if h.scanner is not None:
        h.scanner.stop()


def file_bytes(folder: Path, key: str) -> tuple[str, bytes] | None:
    """(download name, content) of the alignment, the route or the newest recording, or None."""
    if key == "alignment":
        path = folder / "alignment.json"
    elif key == "route":
        path = folder / "route" / "route.json"
    else:
        recs = sorted((folder / "recordings").glob("*.rrd"), key=lambda p: p.stat().st_mtime)
        path = recs[-1] if recs else folder / "recordings" / "none.rrd"
    if not path.is_file():
        return None
    name = f"{folder.name}-{path.name}" if key != "recording" else path.name
    return name, path.read_bytes()

