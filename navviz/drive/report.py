"""The closed-loop benchmark report: a table per model and GPS bias, the completion-vs-bias
plot (one line per model), and the per-run rows beside it (``.json``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from navviz.drive.config import DriveConfig
from navviz.evaluate.metrics import wilson_interval
from navviz.session import atomic_write_bytes

FIGURES = ("completion_pct", "wrong_turns", "collisions_vehicle", "collisions_pedestrian", "collisions_building",
           "off_road_s", "left_of_centre_s", "mean_speed_mps", "interventions", "driven_km")


def label_tags(config: dict) -> list[str]:
    """What sets a run apart from its model's default: its weights folder when not the shipped
    weights, and its planner stop cost when not the default (a run recorded before the setting
    existed reads back with its old value, ``DriveConfig.from_dict``)."""
    tags = [Path(config["weights"]).name] if config.get("weights") else []
    stop = DriveConfig.from_dict(config).stop_cost_per_m
    return tags + ([] if stop == DriveConfig.stop_cost_per_m else [f"stop cost {stop:g}"])


def model_label(config: dict) -> str:
    """A run's model as the report names it, with its ``label_tags`` in brackets, so that a
    resumed report keeps runs of another setting as rows of their own."""
    return " ".join([config["model"], *(f"({t})" for t in label_tags(config))])


def aggregate(rows: list[dict]) -> dict[tuple[str, float], dict]:
    """Per (model label, GPS bias): the model and whether its label is tagged (for the plot),
    runs, failed runs, routes completed (no intervention) % with its 95 % Wilson interval (10
    routes leave a wide one: 7 of 10 is 40-89 %), mean completion %, sums of wrong turns and
    collisions, means of the times and speed, and interventions per km over all the km driven."""
    groups: dict[tuple[str, float], list[dict]] = {}
    for r in rows:
        c = r["config"]
        groups.setdefault((model_label(c), float(c["gps_bias_m"])), []).append(r)
    out = {}
    for key, rs in sorted(groups.items()):
        ok = [r["score"] for r in rs if r["score"] is not None]
        c = rs[0]["config"]
        agg: dict = {"model": c["model"], "tagged": bool(label_tags(c)), "runs": len(rs), "failed": len(rs) - len(ok)}
        if ok:
            col = {f: np.array([s[f] for s in ok], float) for f in FIGURES}
            km = col["driven_km"].sum()
            hits = sum(bool(s["completed"]) for s in ok)
            agg |= {
                "completed_pct": 100.0 * hits / len(ok),
                "completed_ci_pct": tuple(100.0 * v for v in wilson_interval(hits, len(ok))),
                "completion_pct": float(col["completion_pct"].mean()),
                "wrong_turns": int(col["wrong_turns"].sum()),
                "collisions": (int(col["collisions_vehicle"].sum()), int(col["collisions_pedestrian"].sum()),
                               int(col["collisions_building"].sum())),
                "off_road_s": float(col["off_road_s"].mean()),
                "left_of_centre_s": float(col["left_of_centre_s"].mean()),
                "mean_speed_mps": float(col["mean_speed_mps"].mean()),
                "interventions_per_km": float(col["interventions"].sum() / km) if km > 0 else float("nan"),
                "km": float(km),
            }
        out[key] = agg
    return out


def table(agg: dict[tuple[str, float], dict]) -> list[str]:
    """The Markdown table of ``aggregate``."""
    head = ("| model | GPS bias m | runs | routes completed % | 95 % interval | completion % | wrong turns "
            "| collisions veh / ped / bldg | off-road s / run | left of centre s / run | mean speed m/s "
            "| interventions / km | km |")
    columns = head.count("|") - 1
    lines = [head, "|" + "---|" * columns]
    for (model, bias), a in agg.items():
        if "completion_pct" not in a:
            lines.append(f"| {model} | {bias:g} | {a['runs']} ({a['failed']} failed) |" + " - |" * (columns - 3))
            continue
        runs = f"{a['runs']}" + (f" ({a['failed']} failed)" if a["failed"] else "")
        v, p, b = a["collisions"]
        lo, hi = a["completed_ci_pct"]
        lines.append(f"| {model} | {bias:g} | {runs} | {a['completed_pct']:.0f} | {lo:.0f}-{hi:.0f} | {a['completion_pct']:.1f} | "
                     f"{a['wrong_turns']} | {v} / {p} / {b} | {a['off_road_s']:.1f} | {a['left_of_centre_s']:.1f} | "
                     f"{a['mean_speed_mps']:.1f} | {a['interventions_per_km']:.1f} | {a['km']:.2f} |")
    return lines


def plot(agg: dict[tuple[str, float], dict], png: Path) -> None:
    """Completion % against GPS bias, one line per model (a model run at one bias: a flat line)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    biases = sorted({b for _, b in agg})
    first = {m: a for (m, _), a in agg.items()}  # each label's model and tag
    bases = sorted({a["model"] for a in first.values()})  # a tagged row (other weights, stop cost) keeps its model's colour
    colour = {b: plt.get_cmap("tab10")(i % 10) for i, b in enumerate(bases)}
    fig, ax = plt.subplots(figsize=(9, 4.5), dpi=110)
    for model in sorted(first):
        pts = [(b, a["completion_pct"]) for (m, b), a in agg.items() if m == model and "completion_pct" in a]
        if not pts:
            continue
        x, y = zip(*sorted(pts))
        tagged = first[model]["tagged"]  # drawn thin: the untagged rows are the report's own runs
        style: dict[str, Any] = dict(color=colour[first[model]["model"]], lw=1.0 if tagged else 2.0,
                                     alpha=0.45 if tagged else 1.0)
        if len(x) == 1 and len(biases) > 1:
            ax.plot([biases[0], biases[-1]], [y[0]] * 2, "--", label=f"{model} (no GPS)", **style)
        else:
            ax.plot(x, y, ":" if tagged else "o-", label=model, **style)
    ax.set_xlabel("GPS bias, standard deviation per axis (m)")
    ax.set_ylabel("route completion (%)")
    ax.set_ylim(0, 105)
    ax.grid(alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    tmp = png.with_name(png.stem + ".tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(png)


def write_report(rows: list[dict], out_md: Path, command: str, wall_s: float, notes: list[str], jobs: int = 1) -> None:
    """``out_md`` (Markdown), ``out_md.png`` (the plot) and ``out_md.json`` (every run's summary);
    ``wall_s`` the elapsed time of this invocation, ``jobs`` how many runs went at once."""
    out_md = Path(out_md)
    agg = aggregate(rows)
    png = out_md.with_suffix(".png")
    plot(agg, png)
    routes = sorted({(r["config"]["world_seed"], r["config"]["route"]) for r in rows})
    run_s = float(sum(r["wall_s"] for r in rows))
    lines = ["# Closed-loop driving without precise localization", "",
             f"Reproduce: `{command}`", "",
             f"{len(rows)} runs; the runs' own wall times sum to {run_s / 60:.1f} min ({run_s / 60 / jobs:.1f} min "
             f"on {jobs} parallel jobs); this invocation took {wall_s / 60:.1f} min.", "",
             f"Routes ({len(routes)}): " + ", ".join(f"world {w} `{r}`" for w, r in routes) + ".", "",
             *[line for n in notes for line in (n, "")], *table(agg), "", f"![completion vs GPS bias]({png.name})", ""]
    failed = [r for r in rows if r["score"] is None or r["partial"]]
    if failed:
        lines += ["Runs that stopped early:", ""]
        lines += [f"- {r['config']['model']} world {r['config']['world_seed']} `{r['config']['route']}` bias "
                  f"{r['config']['gps_bias_m']:g}: {r['status']}" for r in failed]
    atomic_write_bytes(out_md, ("\n".join(lines) + "\n").encode())
    atomic_write_bytes(out_md.with_suffix(".json"), json.dumps(rows, indent=1).encode())
