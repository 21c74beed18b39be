"""Aggregate evaluation records into the paper's tables, as JSON, Markdown and CSV."""

from __future__ import annotations

import csv
import io
import math
from typing import Any

import numpy as np

from navviz.directions import DIRECTIONS
from navviz.evaluate import paper
from navviz.evaluate.likelihood import CHANCE_NLL
from navviz.evaluate.metrics import wilson_interval
from navviz.evaluate.run import EvalConfig, Records


def _mean(rows: list[dict], key: str) -> float:
    vals = np.array([r[key] for r in rows], dtype=np.float64)
    vals = vals[np.isfinite(vals)]
    return float(vals.mean()) if len(vals) else float("nan")


def _path_row(rows: list[dict]) -> dict[str, float]:
    return {"iou_pct": 100 * _mean(rows, "iou"), "cover_rate_pct": 100 * _mean(rows, "cover_rate"),
            "dyaw_deg": _mean(rows, "dyaw_deg"), "frames": len(rows)}


def _miss_row(rows: list[dict]) -> dict[str, float]:
    return {"beyond_pct": 100 * _mean(rows, "miss_beyond"), "beyond_obstacle_pct": 100 * _mean(rows, "miss_beyond_obstacle"),
            "beyond_limit_pct": 100 * _mean(rows, "miss_beyond_limit"), "within_pct": 100 * _mean(rows, "miss_within")}


def _nll_row(rows: list[dict]) -> dict[str, float]:
    out: dict[str, float] = {}
    for d in ("5m", "10m"):
        nll = _mean(rows, f"nll_{d}")
        out[f"nll_{d}"] = nll
        out[f"prob_{d}"] = math.exp(-nll) if math.isfinite(nll) else float("nan")
    return out


def tables(rec: Records, cfg: EvalConfig) -> dict[str, Any]:
    """The report as a JSON-ready dict: tables I-III, the IOU curve, compliance, paper figures."""
    models = list(dict.fromkeys(r["model"] for r in rec.rows))
    sel = {(m, c): [r for r in rec.rows if r["model"] == m and r["condition"] == c] for m in models
           for c in {r["condition"] for r in rec.rows}}

    def cond(e: float) -> str:
        return "precise" if e == 0.0 else f"gps_{e:g}m"

    t1 = {m: {**_path_row(sel[(m, "precise")]), "paper": paper.TABLE_I.get(m)} for m in models}
    t2 = {m: {lv: {**_path_row(sel[(m, lv)]), "paper": paper.TABLE_II.get(m, {}).get(lv)} for lv in paper.LEVELS}
          for m in models}
    misses = {m: _miss_row(sel[(m, "precise")]) for m in models}
    t3 = {m: {**_nll_row(sel[(m, "precise")]), "paper": paper.TABLE_III.get(m)} for m in models}
    t3_gps = {m: {f"{e:g}": _nll_row(sel[(m, cond(e))]) for e in cfg.gps_errors_m} for m in models}
    curve = {m: {f"{e:g}": 100 * _mean(sel[(m, cond(e))], "iou") for e in cfg.curve_errors_m} for m in models}
    comp: dict[str, Any] = {}
    for m in models:
        rows = [r for r in rec.compliance if r["model"] == m]
        if rows:
            hits = sum(bool(r["ok"]) for r in rows)
            lo, hi = wilson_interval(hits, len(rows))
            comp[m] = {"pct": 100 * (hits / len(rows)), "probes": len(rows),
                       "interval_95_pct": [100 * lo, 100 * hi],
                       "by_told": {t: 100 * float(np.mean([r["ok"] for r in rows if r["told"] == t]))
                                   for t in DIRECTIONS if any(r["told"] == t for r in rows)},
                       "misses": [{k: r[k] for k in ("session", "frame", "told", "went")} for r in rows if not r["ok"]]}
    sizes = list(dict.fromkeys(r["input_hw"] for r in rec.ceiling))
    ceiling = {hw: _path_row([r for r in rec.ceiling if r["input_hw"] == hw]) for hw in sizes}
    frames = len({(r["session"], r["frame"]) for r in rec.rows})  # (frame numbers repeat across drives)
    out = {"frames": frames, "models": models, "table_I": t1, "ceiling": ceiling, "cover_misses": misses,
           "table_II": t2, "table_III": t3, "table_III_gps": t3_gps, "iou_vs_gps_error": curve, "compliance": comp,
           "config": {"stride": cfg.stride, "seed": cfg.seed, "threshold": cfg.threshold},
           "sessions": list(dict.fromkeys(r["session"] for r in rec.rows))}
    if cfg.honest:
        out.update(honest_tables(models, sel, rec.default_model, cfg))
    return out


def _norm_row(rows: list[dict]) -> dict[str, float]:
    return {f"nll_norm_{d}": _mean(rows, f"nll_norm_{d}") for d in ("5m", "10m")}


def honest_tables(models: list[str], sel: dict, default_model: str | None, cfg: EvalConfig) -> dict[str, Any]:
    """The issue-18 additions: the GPS-only condition beside the precise pose, and Table III
    normalised (``nll_norm_*``, among a lattice of arcs; its chance, the mean log of the candidates
    scored, is the same for every model) beside the paper's ``nll_*``."""
    gps = {m: {**_path_row(sel[(m, "gps_only")]), **_nll_row(sel[(m, "gps_only")]), **_norm_row(sel[(m, "gps_only")])}
           for m in models}
    norm = {m: {c: {**_norm_row(sel[(m, c)]), **_nll_row(sel[(m, c)])} for c in ("precise", "gps_only")} for m in models}
    return {"default_model": default_model, "instruction_style": cfg.instruction_style, "gps_only": gps,
            "table_III_norm": norm, "chance_nll_norm": _chance(sel[(models[0], "precise")]) if models else {}}


def _chance(rows: list[dict]) -> dict[str, float]:
    """What a constant map scores on these rows: the mean log of each frame's scored candidates
    (at most ``CHANCE_NLL`` = log N_ARCS, less where arcs leave the view)."""
    return {d: _mean(rows, f"nll_chance_{d}") if any(f"nll_chance_{d}" in r for r in rows) else CHANCE_NLL
            for d in ("5m", "10m")}


def _f(x: float | None, nd: int = 2) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.{nd}f}"


def markdown(t: dict[str, Any]) -> str:
    """The report as Markdown, our figures beside the paper's."""
    L = [f"# navviz evaluation ({t['frames']} frames)", "",
         "Ours vs the paper (in brackets). `geometric` = the drawn route placed with the erroneous pose.", "",
         "## Table I: instruction at the precise pose", "",
         "| model | IOU % | cover_rate % | dyaw deg |", "|---|---|---|---|"]
    for m, r in t["table_I"].items():
        p = r["paper"] or (None, None, None)
        L.append(f"| {m} | {_f(r['iou_pct'])} ({_f(p[0])}) | {_f(r['cover_rate_pct'])} ({_f(p[1])}) "
                 f"| {_f(r['dyaw_deg'])} ({_f(p[2])}) |")
    for hw, r in t.get("ceiling", {}).items():
        L += ["", f"Ceiling at the network's {hw} input: the weak label resized to that size (as a training target)",
              f"and back (as the predictor's output) scores IOU {_f(r['iou_pct'])} %, "
              f"cover_rate {_f(r['cover_rate_pct'])} %,",
              f"dyaw {_f(r['dyaw_deg'])} deg: what a perfect network of that size would get."]
    L += ["", "### Where the centre line misses (precise pose)", "",
          "Shares of the predicted centre line outside the real mask: in rows beyond the real mask's far end",
          "and in rows the real mask spans (beside it). Beyond, split by where the weak label ends: at a laser",
          "obstacle (a vehicle or pedestrian on the way: the line runs into it) or at its length limit or",
          "the drive's end (nothing is known there). cover_rate + beyond + beside = 100 %.", "",
          "| model | cover_rate % | beyond the label % | of it: at an obstacle % | at its limit % "
          "| beside the real path % |", "|---|---|---|---|---|---|"]
    for m, r in t["cover_misses"].items():
        L.append(f"| {m} | {_f(t['table_I'][m]['cover_rate_pct'])} | {_f(r['beyond_pct'])} "
                 f"| {_f(r.get('beyond_obstacle_pct'))} | {_f(r.get('beyond_limit_pct'))} | {_f(r['within_pct'])} |")
    L += ["", "## Table II: localization-error levels (IOU % / cover_rate % / dyaw deg)", "",
          "| model | minor | moderate | hard |", "|---|---|---|---|"]
    for m, lv in t["table_II"].items():
        cells = []
        for name in paper.LEVELS:
            r = lv[name]
            p = r["paper"] or (None, None, None)
            cells.append(f"{_f(r['iou_pct'])} / {_f(r['cover_rate_pct'])} / {_f(r['dyaw_deg'])} "
                         f"({_f(p[0])} / {_f(p[1])} / {_f(p[2])})")
        L.append(f"| {m} | " + " | ".join(cells) + " |")
    L += ["", "## Table III: trajectory NLL (probability exp(-NLL)), precise pose", "",
          "| model | 5 m | 10 m |", "|---|---|---|"]
    for m, r in t["table_III"].items():
        p = r["paper"] or {}
        L.append(f"| {m} | {_f(r['nll_5m'], 3)} ({_f(r['prob_5m'], 2)}) [{_f(p.get('5m'), 3)}] "
                 f"| {_f(r['nll_10m'], 3)} ({_f(r['prob_10m'], 2)}) [{_f(p.get('10m'), 3)}] |")
    errs = list(next(iter(t["table_III_gps"].values())).keys())
    L += ["", "## Table III at GPS errors: NLL 5 m / 10 m", "",
          "| model | " + " | ".join(f"{e} m" for e in errs) + " |", "|---|" + "---|" * len(errs)]
    for m, by in t["table_III_gps"].items():
        L.append(f"| {m} | " + " | ".join(f"{_f(by[e]['nll_5m'], 3)} / {_f(by[e]['nll_10m'], 3)}" for e in errs) + " |")
    errs = list(next(iter(t["iou_vs_gps_error"].values())).keys())
    L += ["", "## IOU % vs GPS error", "", "| model | " + " | ".join(f"{e} m" for e in errs) + " |",
          "|---|" + "---|" * len(errs)]
    for m, by in t["iou_vs_gps_error"].items():
        L.append(f"| {m} | " + " | ".join(_f(by[e], 1) for e in errs) + " |")
    if t["compliance"]:
        L += ["", "## Instruction compliance at junctions", "",
              "| model | followed % | 95 % interval | probes | by instruction | missed (frame: told -> went) |",
              "|---|---|---|---|---|---|"]
        for m, c in t["compliance"].items():
            by = ", ".join(f"{k} {_f(v, 0)} %" for k, v in c["by_told"].items())
            missed = _missed(c["misses"])
            lo, hi = c["interval_95_pct"]
            L.append(f"| {m} | {_f(c['pct'], 1)} | {_f(lo, 0)}-{_f(hi, 0)} | {c['probes']} | {by} | {missed} |")
        L += ["", "The interval is Wilson's 95 % score interval of the rate: with this many probes, a",
              "model's true rate can lie that far from the one measured."]
    if "gps_only" in t:
        L += honest_markdown(t)
    return "\n".join(L) + "\n"


def honest_markdown(t: dict[str, Any]) -> list[str]:
    """Markdown of ``honest_tables``: GPS-only beside precise, and the normalised Table III."""
    L = ["", f"## GPS-only localization (instruction style `{t['instruction_style']}`, default model "
         f"`{t['default_model']}`)", "",
         "The crop at the latest low-cost GPS fix, turned to the GPS track's heading; no precise pose and no",
         "alignment. Precise-pose IOU beside it for the difference.", "",
         "| model | IOU % | precise IOU % | cover_rate % | dyaw deg | nll_5m | nll_norm_5m | nll_norm_10m |",
         "|---|---|---|---|---|---|---|---|"]
    for m, r in t["gps_only"].items():
        L.append(f"| {m} | {_f(r['iou_pct'])} | {_f(t['table_I'][m]['iou_pct'])} | {_f(r['cover_rate_pct'])} "
                 f"| {_f(r['dyaw_deg'])} | {_f(r['nll_5m'], 3)} | {_f(r['nll_norm_5m'], 3)} | {_f(r['nll_norm_10m'], 3)} |")
    ch = t["chance_nll_norm"]
    L += ["", "## Table III normalised: the human trajectory among a lattice of arcs", "",
          "-log p of the way the human went among 21 arcs of constant curvature (turning radius >= 5 m, the human's",
          "trajectory in place of the nearest arc), each scored by the paper's figure on its seen cells,",
          f"p ~ exp(-score). Chance (a constant map): {_f(ch.get('5m'), 3)} at 5 m, {_f(ch.get('10m'), 3)} at 10 m",
          "(log of the arcs in view); lower is better. Cells the camera does not see never count: the blind zone",
          "in front of the bumper, which the cost map fills from the prediction, never enters. Beside it the",
          "paper's unnormalised `nll_5m` / `nll_10m` (the mean -log potential of the cells driven through, blind",
          "zone filled): a map that calls every cell path scores about 0 there.", "",
          "| model | nll_norm_5m | nll_norm_10m | nll_norm_5m GPS-only | nll_norm_10m GPS-only | nll_5m | nll_10m |",
          "|---|---|---|---|---|---|---|"]
    for m, by in t["table_III_norm"].items():
        p, g = by["precise"], by["gps_only"]
        L.append(f"| {m} | {_f(p['nll_norm_5m'], 3)} | {_f(p['nll_norm_10m'], 3)} | {_f(g['nll_norm_5m'], 3)} "
                 f"| {_f(g['nll_norm_10m'], 3)} | {_f(p['nll_5m'], 3)} | {_f(p['nll_10m'], 3)} |")
    return L


def _missed(misses: list[dict], most: int = 8) -> str:
    """'494: left -> straight, ...' (session-qualified when probes come from several drives)."""
    if not misses:
        return "none"
    many = len({r["session"] for r in misses}) > 1
    parts = [f"{r['session'] + ' ' if many else ''}{r['frame']}: {r['told']} -> {r['went'] or 'no path'}"
             for r in misses[:most]]
    return ", ".join(parts) + (f", ... ({len(misses) - most} more)" if len(misses) > most else "")


def csv_text(t: dict[str, Any]) -> str:
    """Long-form CSV: table, model, condition, metric, ours, paper."""
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["table", "model", "condition", "metric", "ours", "paper"])
    names = ("iou_pct", "cover_rate_pct", "dyaw_deg")
    for m, r in t["table_I"].items():
        for k, name in enumerate(names):
            w.writerow(["I", m, "precise", name, r[name], r["paper"][k] if r["paper"] else ""])
    for hw, r in t.get("ceiling", {}).items():
        for name in names:
            w.writerow(["I_ceiling", f"label@{hw}", "precise", name, r[name], ""])
    for m, r in t["cover_misses"].items():
        for name in ("beyond_pct", "beyond_obstacle_pct", "beyond_limit_pct", "within_pct"):
            w.writerow(["I_misses", m, "precise", f"cover_miss_{name}", r[name], ""])
    for m, lv in t["table_II"].items():
        for level, r in lv.items():
            for k, name in enumerate(names):
                w.writerow(["II", m, level, name, r[name], r["paper"][k] if r["paper"] else ""])
    for m, r in t["table_III"].items():
        for d in ("5m", "10m"):
            w.writerow(["III", m, "precise", f"nll_{d}", r[f"nll_{d}"], (r["paper"] or {}).get(d, "")])
    for m, by in t["table_III_gps"].items():
        for e, r in by.items():
            for d in ("5m", "10m"):
                w.writerow(["III_gps", m, f"{e}m", f"nll_{d}", r[f"nll_{d}"], ""])
    for m, by in t["iou_vs_gps_error"].items():
        for e, v in by.items():
            w.writerow(["iou_curve", m, f"{e}m", "iou_pct", v, ""])
    for m, c in t["compliance"].items():
        w.writerow(["compliance", m, "junctions", "followed_pct", c["pct"], ""])
        w.writerow(["compliance", m, "junctions", "interval_95_lo_pct", c["interval_95_pct"][0], ""])
        w.writerow(["compliance", m, "junctions", "interval_95_hi_pct", c["interval_95_pct"][1], ""])
        for r in c["misses"]:
            w.writerow(["compliance_miss", m, f"{r['session']}:{r['frame']}", f"told_{r['told']}", r["went"] or "", ""])
    return buf.getvalue()

