"""Check weak labels against the simulator's truth: how much of the labelled path is drivable."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from navviz.errors import NavvizError
from navviz.labels.weak import LabelConfig, weak_label
from navviz.session import Session
from navviz.session.classes import NAMES, drivable_mask


@dataclass(frozen=True)
class LabelCheck:
    """Totals over the checked frames: ``share`` = drivable path pixels / path pixels;
    ``per_frame_share (n,)`` (NaN for frames without path pixels); ``off_classes`` counts
    of the non-drivable truth classes under path pixels, by class name."""

    frames: np.ndarray
    path_px: int
    drivable_px: int
    per_frame_share: np.ndarray
    off_classes: dict[str, int]

    @property
    def share(self) -> float:
        return self.drivable_px / self.path_px if self.path_px else float("nan")


def check_labels(session: Session, frames: Iterable[int], config: LabelConfig | None = None) -> LabelCheck:
    """Label ``frames`` and compare the path pixels with ``session.truth_classes``."""
    config = config or LabelConfig()
    if not session.manifest.has_truth:
        raise NavvizError(f"{session.folder}: no simulator truth to check the labels against")
    frames = np.asarray(list(frames), dtype=np.int64)
    path_px = drivable_px = 0
    shares = np.full(len(frames), np.nan)
    off = np.zeros(256, np.int64)
    for k, i in enumerate(frames):
        mask = weak_label(session, int(i), config).path_mask
        truth = session.truth_classes(int(i))
        if truth is None:
            raise NavvizError(f"{session.folder}: frame {int(i)} has no truth class image")
        ok = drivable_mask(truth)[mask]
        path_px += int(mask.sum())
        drivable_px += int(ok.sum())
        if mask.any():
            shares[k] = ok.mean()
        off += np.bincount(truth[mask][~ok], minlength=256)
    names = {NAMES.get(c, str(c)): int(n) for c, n in enumerate(off) if n}
    return LabelCheck(frames, path_px, drivable_px, shares, names)
