"""Probing the model: instruction source, GPS offset (with presets), variant, compare."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from navviz.route import LEVELS, sample_offset
from navviz.ui.panels.common import from_user
from navviz.ui.pipeline import SOURCES
from navviz.ui.state import AppState

SOURCE_LABELS = {"route": "aligned route", "straight": "go straight", "left": "turn left", "right": "turn right"}


@dataclass
class Handles:
    source: Any
    lateral: Any
    longitudinal: Any
    heading: Any
    presets: Any
    variant: Any
    compare: Any
    preset_info: Any = None
    preset: tuple = ("none", (0.0, 0.0, 0.0))  # the last preset applied and its offset


def preset_offset(level: str, rng: np.random.Generator) -> tuple[float, float, float]:
    """(lateral m, longitudinal m, heading deg) for a preset: a random direction at the
    level's distance ('random' picks a level too): the route stage's sampler, the paper's
    levels (offsets of 0-6 %, 6-12 %, 12-18 % of the instruction, ~1, 2.5, 4 m)."""
    if level == "random":
        level = str(rng.choice(list(LEVELS)))
    off = sample_offset(level, rng)
    return float(off.lateral_m), float(off.longitudinal_m), float(np.degrees(off.yaw_rad))


def build(client: Any, state: AppState, variants: list[str], rng: np.random.Generator) -> Handles:
    gui = client.gui
    with gui.add_folder("Probe the model", order=2):
        source = gui.add_dropdown("Instruction", [SOURCE_LABELS[s] for s in SOURCES],
                                  initial_value=SOURCE_LABELS[state.probe.source])
        lat = gui.add_number("GPS lateral (m)", 0.0, step=0.1, min=-20.0, max=20.0,
                             hint="+ moves the GPS fix to the LEFT of the route heading, - to the right")
        lon = gui.add_number("GPS longitudinal (m)", 0.0, step=0.1, min=-20.0, max=20.0,
                             hint="+ moves the GPS fix AHEAD along the route heading, - behind")
        hdg = gui.add_number("GPS heading (deg)", 0.0, step=0.5, min=-90.0, max=90.0,
                             hint="+ turns the instruction counter-clockwise (to the left)")
        presets = gui.add_button_group("Offset preset", ("none", "minor", "moderate", "hard", "random"))
        preset_info = gui.add_markdown("")
        variant = gui.add_dropdown("Model variant", variants, initial_value=state.probe.variant
                                   if state.probe.variant in variants else variants[0])
        compare = gui.add_checkbox("Compare straight / left / right", False)
    h = Handles(source, lat, lon, hdg, presets, variant, compare, preset_info)
    by_label = {v: k for k, v in SOURCE_LABELS.items()}
    # every value is checked here: a browser (or a hand-made websocket message) may send any;
    # one outside the widget's options or range redraws what the state holds
    source.on_update(from_user(lambda _: state.set_probe(**_known("source", by_label.get(source.value)))))
    lat.on_update(from_user(lambda _: state.set_probe(**_finite("lateral_m", lat.value, 20.0))))
    lon.on_update(from_user(lambda _: state.set_probe(**_finite("longitudinal_m", lon.value, 20.0))))
    hdg.on_update(from_user(lambda _: state.set_probe(**_finite("heading_deg", hdg.value, 90.0))))
    variant.on_update(from_user(lambda _: state.set_probe(
        **_known("variant", variant.value if variant.value in variants else None))))
    compare.on_update(from_user(lambda _: state.set_probe(compare=bool(compare.value))))

    @presets.on_click
    def _(_: Any) -> None:
        level = presets.value
        if level not in LEVELS and level not in ("none", "random"):
            state.set()
            return
        a, b, c = (0.0, 0.0, 0.0) if level == "none" else preset_offset(level, rng)
        off = (round(a, 2), round(b, 2), round(c, 1))
        h.preset = (level, off)
        state.set_probe(lateral_m=off[0], longitudinal_m=off[1], heading_deg=off[2])

    return h


def preset_text(preset: tuple, offset: tuple[float, float, float]) -> str:
    """Which offset is active: the preset last applied (if the fields still hold it), else
    "custom", with the distance on the ground."""
    level, applied = preset
    dist = float(np.hypot(offset[0], offset[1]))
    if not any(offset):
        name = "none (the GPS fix as recorded)"
    elif tuple(offset) == tuple(applied):
        lo, hi = LEVELS.get(level, (0.0, 0.0))
        name = f"**{level}** ({100 * lo:.0f}-{100 * hi:.0f} % of the instruction)" if level in LEVELS else f"**{level}**"
    else:
        name = "**custom**"
    return f"<small>active offset: {name} · {dist:.2f} m, {offset[2]:+.1f}°</small>"


def _known(field: str, value: Any) -> dict[str, Any]:
    """``{field: value}``, or no change when the value is not one the widget offers."""
    return {} if value is None else {field: value}


def _finite(field: str, value: Any, limit: float) -> dict[str, float]:
    """``{field: value}`` clipped to +-``limit``, or no change when it is not a finite number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return {}
    return {field: float(np.clip(v, -limit, limit))} if np.isfinite(v) else {}


def update(h: Handles, state: AppState) -> None:
    p = state.probe
    h.source.value = SOURCE_LABELS[p.source]
    h.lateral.value = p.lateral_m
    h.longitudinal.value = p.longitudinal_m
    h.heading.value = p.heading_deg
    h.compare.value = p.compare
    h.preset_info.content = preset_text(h.preset, (p.lateral_m, p.longitudinal_m, p.heading_deg))
    if p.variant in h.variant.options:
        h.variant.value = p.variant
