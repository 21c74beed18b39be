"""What a study of a drive needs beside the current frame: where the junctions are, and how
the current model does over the whole drive (its worst and missed frames, metric curves).

``route_junctions`` finds the turns of the aligned route (where its heading changes by more
than ``min_turn_deg`` within ``window_m``) and the frame aligned to each; ``truth_junctions``
reads the simulator's ``truth/junctions.json`` when the session has one. ``DriveScan``
computes the per-frame metrics of one probe over the drive on a low-priority thread (the
same ``compute_frame`` as the page), so the page stays responsive while it runs.
"""

from __future__ import annotations

import json
import os
import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from navviz.labels import weak_label
from navviz.ui.pipeline import DriveContext, Probe, compute_frame

METRICS = ("iou", "cover_rate", "dyaw_deg", "nll_5m")
MISSED_COVER_RATE = 0.5  # a frame is "missed" when less than half the predicted centre line is on the real path


@dataclass(frozen=True)
class Junction:
    """A junction of the drive: the frame aligned to it, its route point, the turn there
    (degrees, + left) and where it comes from ("route" turn or simulator "truth")."""

    frame: int
    route_index: int
    turn_deg: float
    source: str

    @property
    def label(self) -> str:
        kind = "straight" if abs(self.turn_deg) < 20 else ("left" if self.turn_deg > 0 else "right")
        return f"frame {self.frame} · {kind} {abs(self.turn_deg):.0f}° · {self.source}"


def route_junctions(ctx: DriveContext, window_m: float = 12.0, min_turn_deg: float = 35.0) -> list[Junction]:
    """The route's turns: route points where the heading turns by more than ``min_turn_deg``
    between ``window_m`` before and after; one per turn (its sharpest point), with the first
    frame aligned to it."""
    xy = np.asarray(ctx.rp.xy_m, np.float64)
    if len(xy) < 3:
        return []
    seg = np.diff(xy, axis=0)
    heading = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
    s = np.r_[0.0, np.cumsum(np.linalg.norm(seg, axis=1))]
    mid = 0.5 * (s[:-1] + s[1:])
    before = np.interp(mid - window_m / 2, mid, heading)
    after = np.interp(mid + window_m / 2, mid, heading)
    turn = np.degrees(after - before)
    out, k, n = [], 0, len(turn)
    route_index = np.asarray(ctx.alignment.route_index)
    while k < n:
        if abs(turn[k]) < min_turn_deg:
            k += 1
            continue
        end = k
        while end + 1 < n and abs(turn[end + 1]) >= min_turn_deg and np.sign(turn[end + 1]) == np.sign(turn[k]):
            end += 1
        run = np.abs(turn[k:end + 1])
        sharp = np.flatnonzero(run >= 0.95 * run.max())  # the middle of the sharpest stretch: the corner
        best = k + int(sharp[len(sharp) // 2]) + 1  # (segment i ends at route point i + 1)
        frames = np.flatnonzero(route_index >= best)
        if len(frames):
            out.append(Junction(int(frames[0]), best, float(turn[best]), "route"))
        k = end + 1
    return out


def truth_junctions(ctx: DriveContext) -> list[Junction]:
    """The simulator's junctions (``truth/junctions.json``: frame, options, taken turn), if any."""
    path = ctx.session.folder / "truth" / "junctions.json"
    if not path.is_file():
        return []
    try:
        items = json.loads(path.read_text())
    except (OSError, ValueError):
        return []
    out = []
    for j in items if isinstance(items, list) else []:
        try:
            f = int(j["frame"])
        except (KeyError, TypeError, ValueError):
            continue
        if 0 <= f < ctx.session.num_frames:
            taken = str(j.get("taken", j.get("turn", "")))
            turn = {"left": 90.0, "right": -90.0}.get(taken, 0.0)
            out.append(Junction(f, int(ctx.alignment.route_index[f]), turn, "truth"))
    return out


def junctions(ctx: DriveContext) -> list[Junction]:
    """Route turns and simulator junctions, by frame."""
    return sorted(route_junctions(ctx) + truth_junctions(ctx), key=lambda j: (j.frame, j.source))


@dataclass(frozen=True)
class ScanResult:
    """Per-frame metrics of one probe over the scanned frames: ``frames (n,) int``,
    ``metrics[name] (n,) float64`` (NaN where not defined)."""

    probe: Probe
    frames: np.ndarray
    metrics: dict[str, np.ndarray]

    def worst(self, k: int = 10) -> list[tuple[int, float]]:
        """(frame, IOU) of the ``k`` frames of lowest IOU (frames with a real path only)."""
        iou = self.metrics["iou"]
        ok = np.flatnonzero(np.isfinite(iou))
        order = ok[np.argsort(iou[ok], kind="stable")][:k]
        return [(int(self.frames[i]), float(iou[i])) for i in order]

    def missed(self) -> list[tuple[int, float]]:
        """(frame, cover_rate) where the predicted centre line is mostly off the real path."""
        cr = self.metrics["cover_rate"]
        idx = np.flatnonzero(np.isfinite(cr) & (cr < MISSED_COVER_RATE))
        return [(int(self.frames[i]), float(cr[i])) for i in idx]


def scan_frames(num_frames: int, max_frames: int = 120) -> np.ndarray:
    """The frames a scan computes: every one, or evenly spaced up to ``max_frames``."""
    stride = max(1, -(-num_frames // max_frames))
    return np.arange(0, num_frames, stride)


class DriveScan:
    """Compute the metrics of ``probe`` on ``frames`` on a background thread at the lowest
    CPU priority; ``lock`` is the page's compute lock (the stages keep state), taken per
    frame so redraws interleave. ``on_progress(done, total)`` after each frame."""

    def __init__(self, ctx: DriveContext, probe: Probe, frames: np.ndarray,
                 lock: threading.Lock, on_progress: Callable[[int, int], None]) -> None:
        self.ctx, self.probe, self.frames = ctx, probe, np.asarray(frames)
        self.lock, self.on_progress = lock, on_progress
        self.values = {m: np.full(len(self.frames), np.nan) for m in METRICS}
        self.done = 0
        self.error: str | None = None
        self._stop = False
        self.thread = threading.Thread(target=self._run, name="navviz-scan", daemon=True)
        self.thread.start()

    def _run(self) -> None:
        try:
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 19)
        except (AttributeError, OSError):
            pass
        for i, f in enumerate(self.frames):
            if self._stop:
                return
            try:
                label = weak_label(self.ctx.session, int(f))
                with self.lock:
                    res = compute_frame(self.ctx, int(f), self.probe, label)
                for m in METRICS:
                    self.values[m][i] = float(res.metrics.get(m, np.nan))
            except Exception as exc:  # noqa: BLE001 - a frame that cannot be computed stays NaN
                self.error = f"frame {int(f)}: {type(exc).__name__}: {exc}"
            self.done = i + 1
            self.on_progress(self.done, len(self.frames))

    def result(self) -> ScanResult:
        return ScanResult(self.probe, self.frames[: self.done].copy(),
                          {m: v[: self.done].copy() for m, v in self.values.items()})

    def stop(self) -> None:
        self._stop = True
