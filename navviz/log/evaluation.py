"""Logging an evaluation run: metrics over frames and the worst frames (``navviz evaluate --rrd``).

Entities (timeline ``frame``; ``time`` too when stamps are given):

================================  ============  =============================================
evaluation/<series>               Scalars       one metric over the evaluated frames; series
                                                names may nest, e.g. ``rand_per/precise/iou``
evaluation/worst                  TextDocument  markdown table of the worst frames (static)
evaluation/worst_frames           TextLog       one line at each worst frame (jump to it)
================================  ============  =============================================

With a ``session``, the worst frames are also logged in full (camera, laser, pose ...) with
``log_frame``, so a reviewer sees what went wrong there.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import rerun as rr

from navviz.errors import NavvizError
from navviz.log import streams as S
from navviz.log.recording import LoggedFrame, log_frame, log_session_static
from navviz.session import Session

EVALUATION, WORST_DOC, WORST_LOG, COMPLIANCE_LOG = S.EVALUATION, S.WORST_DOC, S.WORST_LOG, S.COMPLIANCE_LOG  # (streams.py names them)


def _time_columns(frames: np.ndarray, stamps_s: np.ndarray | None) -> list[rr.TimeColumn]:
    cols = [rr.TimeColumn(S.FRAME_TIMELINE, sequence=frames)]
    if stamps_s is not None:
        if S.time_is_epoch(float(stamps_s[0])):
            cols.append(rr.TimeColumn(S.TIME_TIMELINE, timestamp=stamps_s))
        else:
            cols.append(rr.TimeColumn(S.TIME_TIMELINE, duration=stamps_s))
    return cols


def log_metric_series(
    rec: rr.RecordingStream, frames: np.ndarray, per_frame_metrics: Mapping[str, np.ndarray],
    stamps_s: np.ndarray | None = None, prefix: str = EVALUATION,
) -> None:
    """Each ``per_frame_metrics[name]: (n,) float`` over ``frames: (n,) int`` as ``<prefix>/<name>``
    Scalars, sent as columns (NaN rows are left out, so plots show gaps, not zeros)."""
    frames = np.asarray(frames, np.int64)
    st = None if stamps_s is None else np.asarray(stamps_s, np.float64)
    for name, values in per_frame_metrics.items():
        v = np.asarray(values, np.float64)
        if v.shape != frames.shape:
            raise NavvizError(f"log_evaluation: metric {name!r} has shape {v.shape}, frames {frames.shape}")
        ok = np.isfinite(v)
        if not ok.any():
            continue
        rec.send_columns(f"{prefix}/{name}", indexes=_time_columns(frames[ok], None if st is None else st[ok]),
                         columns=rr.Scalars.columns(scalars=v[ok]))


def worst_table(frames: Sequence[int], per_frame_metrics: Mapping[str, np.ndarray], worst: Sequence[int]) -> str:
    """Markdown table: one row per worst frame with every metric at that frame."""
    index = {int(f): k for k, f in enumerate(frames)}
    names = list(per_frame_metrics)
    lines = ["| frame | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for f in worst:
        k = index.get(int(f))
        vals = ["" if k is None else f"{float(np.asarray(per_frame_metrics[n])[k]):.3f}" for n in names]
        lines.append(f"| {int(f)} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


def log_evaluation(
    rec: rr.RecordingStream,
    per_frame_metrics: Mapping[str, np.ndarray],
    frames: Sequence[int] | np.ndarray,
    worst: Sequence[int] = (),
    *,
    session: Session | None = None,
    worst_products: Mapping[int, LoggedFrame] | None = None,
    title: str = "worst frames",
    log_static: bool = True,
) -> None:
    """Log an evaluation: every metric over ``frames``, the ``worst`` frames as a table and
    as markers on the timeline, and (given ``session``) those frames in full, with
    ``worst_products[frame]`` (prediction, instruction ...) when given, after the session's
    static streams unless ``log_static`` is False (they are already in ``rec``)."""
    if session is not None and log_static:
        log_session_static(rec, session)
    frames_arr = np.asarray(frames, np.int64)
    stamps = None if session is None else np.asarray(session.frame_stamp_s)[frames_arr]
    log_metric_series(rec, frames_arr, per_frame_metrics, stamps)
    table = worst_table(frames_arr.tolist(), per_frame_metrics, worst)
    rec.log(WORST_DOC, rr.TextDocument(f"# {title}\n\n{table}", media_type=rr.MediaType.MARKDOWN), static=True)
    epoch = None if session is None else S.time_is_epoch(float(session.frame_stamp_s[0]))
    for rank, f in enumerate(worst):
        if session is not None:
            log_frame(rec, session, int(f), (worst_products or {}).get(int(f), LoggedFrame()), epoch=epoch)
        else:
            rec.set_time(S.FRAME_TIMELINE, sequence=int(f))
        rec.log(WORST_LOG, rr.TextLog(f"worst #{rank + 1}: frame {int(f)}", level=rr.TextLogLevel.WARN))


def metrics_from_rows(rows: Sequence[Mapping[str, Any]], metric_keys: Sequence[str],
                      group_keys: Sequence[str] = ("model", "condition")) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Evaluation records (dicts with ``frame``, the ``group_keys`` and metrics) to the
    ``(frames, per_frame_metrics)`` of ``log_evaluation``: series ``<model>/<condition>/<metric>``,
    NaN where a group has no row at a frame."""
    frames = np.array(sorted({int(r["frame"]) for r in rows}), np.int64)
    index = {int(f): k for k, f in enumerate(frames)}
    series: dict[str, np.ndarray] = defaultdict(lambda: np.full(len(frames), np.nan))
    for r in rows:
        group = "/".join(str(r[g]) for g in group_keys if g in r)
        for m in metric_keys:
            if m in r and r[m] is not None:
                series[f"{group}/{m}" if group else m][index[int(r["frame"])]] = float(r[m])
    return frames, dict(series)


def worst_frames(frames: np.ndarray, values: np.ndarray, n: int = 10, higher_is_better: bool = True) -> list[int]:
    """The ``n`` frames with the lowest (or highest) finite ``values: (n,)``, worst first."""
    v = np.asarray(values, np.float64)
    ok = np.flatnonzero(np.isfinite(v))
    order = ok[np.argsort(v[ok] if higher_is_better else -v[ok], kind="stable")]
    return [int(np.asarray(frames)[k]) for k in order[:n]]


EVAL_METRICS = ("iou", "cover_rate", "dyaw_deg", "nll_5m", "nll_10m")


def _worst_by_mean(frames: np.ndarray, series: Mapping[str, np.ndarray], condition: str, metric: str,
                   n: int) -> list[int]:
    """Frames with the lowest mean ``metric`` over the models under ``condition``."""
    picked = [v for k, v in series.items() if k.endswith(f"/{condition}/{metric}")]
    if not picked:
        return []
    with np.errstate(all="ignore"):
        stacked = np.vstack(picked)
        ok = np.isfinite(stacked).any(axis=0)
        mean = np.where(ok, np.nanmean(np.where(np.isfinite(stacked), stacked, np.nan), axis=0), np.nan)
    return worst_frames(frames, mean, n, higher_is_better=metric not in ("dyaw_deg", "nll_5m", "nll_10m"))


def log_compliance(rec: rr.RecordingStream, compliance: Sequence[Mapping[str, Any]]) -> None:
    """Junction compliance probes (dicts with ``model``, ``frame``, ``told``, ``went``, ``ok``) as
    TextLog lines at their frames (WARN where the model did not follow the instruction)."""
    for r in compliance:
        rec.set_time(S.FRAME_TIMELINE, sequence=int(r["frame"]))
        level = rr.TextLogLevel.INFO if r.get("ok") else rr.TextLogLevel.WARN
        rec.log(COMPLIANCE_LOG, rr.TextLog(S.format_event("compliance", **{k: v for k, v in r.items() if k != "frame"}),
                                           level=level))


def log_evaluation_file(
    path: Any, rows: Sequence[Mapping[str, Any]], compliance: Sequence[Mapping[str, Any]] = (),
    metric_keys: Sequence[str] = EVAL_METRICS, worst_by: tuple[str, str] = ("precise", "iou"), n_worst: int = 10,
) -> Any:
    """Write ``navviz evaluate``'s records to the .rrd ``path``: series
    ``evaluation/[<session>/]<model>/<condition>/<metric>`` over frames (rows carrying a
    ``session`` key are grouped under it), the ``n_worst`` frames by the mean of
    ``worst_by = (condition, metric)`` over the models, and the compliance probes.
    Returns the ``RrdSummary`` of the written file."""
    from navviz.log.readback import read_rrd
    from navviz.log.recording import close_recording, new_recording

    if not rows:
        raise NavvizError("log_evaluation_file: no evaluation rows to log")
    rec = new_recording("evaluation", rrd_path=path)
    try:
        by_session: dict[str, list[Mapping[str, Any]]] = defaultdict(list)
        for r in rows:
            by_session[str(r.get("session", ""))].append(r)
        for name, srows in sorted(by_session.items()):
            frames, series = metrics_from_rows(srows, metric_keys, ("model", "condition"))
            worst = _worst_by_mean(frames, series, *worst_by, n_worst)
            prefix = f"{EVALUATION}/{name}" if name else EVALUATION
            log_metric_series(rec, frames, series, prefix=prefix)
            table = worst_table(frames.tolist(), {k: v for k, v in series.items() if f"/{worst_by[0]}/" in k}, worst)
            doc = f"# worst frames{' of ' + name if name else ''} by {worst_by[1]} ({worst_by[0]})\n\n{table}"
            rec.log(f"{WORST_DOC}/{name}" if name else WORST_DOC,
                    rr.TextDocument(doc, media_type=rr.MediaType.MARKDOWN), static=True)
            for rank, f in enumerate(worst):
                rec.set_time(S.FRAME_TIMELINE, sequence=int(f))
                rec.log(WORST_LOG, rr.TextLog(f"worst #{rank + 1}: {name + ' ' if name else ''}frame {int(f)}",
                                              level=rr.TextLogLevel.WARN))
        log_compliance(rec, compliance)
    finally:
        close_recording(rec)
    return read_rrd(path)
