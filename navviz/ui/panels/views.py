"""The 2D views of the current frame, in a panel docked left: the camera image with the
predicted path, the instruction as the model sees it, the map, the metrics; and the
compare view (three fake instructions side by side)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from navviz.directions import DIRECTIONS
from navviz.ui import render, seams
from navviz.ui.mapview import MapCanvas
from navviz.ui.panels.common import Shown, fmt, from_user
from navviz.ui.pipeline import DriveContext, FrameResult
from navviz.ui.state import AppState

MAP_WINDOW_M = 120.0
MAP_PX = 400
VIEWS_WIDTH_PX, CONTROLS_WIDTH_PX = 520, 360
BLANK = np.full((8, 8, 3), 255, np.uint8)


@dataclass
class Handles:
    panel: Any
    camera: Any
    real_mask: Any
    laser: Any
    centre: Any
    instruction: Any
    compare: Any
    map: Any
    metrics: Any
    topview: Any


def build(client: Any, state: AppState) -> Handles:
    gui = client.gui
    panel = gui.add_panel()
    with panel.add_tab("Views"):
        camera = gui.add_image(BLANK, label="Camera + predicted path (green), real path (blue), centre line (yellow)",
                               jpeg_quality=85)
        with gui.add_folder("Overlays", expand_by_default=False):
            real = gui.add_checkbox("Real path mask", state.toggles.real_mask)
            laser = gui.add_checkbox("Laser points projected", state.toggles.laser)
            centre = gui.add_checkbox("Path centre line", state.toggles.centre_line)
        # the three tiles above each other: each as wide as the panel (side by side they were a strip)
        compare = gui.add_image(BLANK, label="Compare, top to bottom: go straight, turn left, turn right "
                                "(instruction top right)", visible=False)
        # JPEG at a high quality: 8x cheaper to encode than PNG (0.25 vs 2 ms), a quarter the bytes
        instruction = gui.add_image(BLANK, label="Instruction (as the model sees it)", format="jpeg", jpeg_quality=95)
        mapimg = gui.add_image(BLANK, label="Map: route (red), trajectory (blue), GPS (orange), DTW links (grey)")
        metrics = gui.add_markdown("")
        topview = gui.add_image(BLANK, label="Cost map, top view: forward up; yellow = path (low cost), dark = costly, "
                                "grey = unseen, red = obstacle; white = planned, green dots = human, red dot = car")
        gui.add_markdown(LEGEND)
    panel.dock_left()
    panel.set_width(VIEWS_WIDTH_PX)
    # the controls docked right: the 3D view is the space between, with the car in its middle
    # (floating, they covered the middle of the canvas, and the car, at 1280 x 800)
    gui.main_panel.dock_right()
    gui.main_panel.set_width(CONTROLS_WIDTH_PX)
    real.on_update(from_user(lambda _: state.set_toggles(real_mask=bool(real.value))))
    laser.on_update(from_user(lambda _: state.set_toggles(laser=bool(laser.value))))
    centre.on_update(from_user(lambda _: state.set_toggles(centre_line=bool(centre.value))))
    return Handles(panel, camera, real, laser, centre, instruction, compare, mapimg, metrics, topview)


LEGEND = (
    "**Legend** · *3D view:* the ground is the map with the cost map painted on it, one colour per cell: "
    "colour = potential (yellow = the predicted path, dark violet = costly), faded grey-teal = unseen cells, red = "
    "laser obstacles; lines: red = route nearby, green = the human's next 15 m, orange = the planned path. With "
    "*Cost map relief* (3D view folder) the cost map is a height field instead (height = cost) and the lines ride "
    "on it. Grey box = the car; north is wherever the map's north lies, the car faces +x. "
    "*Map panel:* red = route, blue = driven trajectory, orange dots / ring = GPS fixes / this frame's GPS, grey = "
    "DTW links frame → route point, magenta ring = the aligned route point, green / purple = pins / breaks, yellow "
    "dot + arrow = the car and its heading. *Instruction:* heading-up, with a scale bar and a north arrow."
)


def dtw_links(state: AppState, frame: int, count: int = 40) -> list[tuple[np.ndarray, np.ndarray]]:
    """(frame xy, aligned route xy) for ``count`` frames around ``frame`` (world metres)."""
    ctx = state.ctx
    assert ctx is not None  # drawn and edited only while a session is open
    n = ctx.session.num_frames
    step = max(1, int(round(10.0 * (MAP_WINDOW_M / 120.0))))
    idx = np.arange(max(0, frame - step * count // 2), min(n, frame + step * count // 2), step)
    return [(ctx.pose_xyzyaw[i, :2], np.asarray(ctx.alignment.xy_m[i])) for i in idx]


def update(h: Handles, state: AppState, res: FrameResult, canvas: MapCanvas, shown: Shown) -> None:
    """Push the views of ``res`` (computed for ``state``'s frame and probe); a view whose
    inputs are the same as last pushed is left as it is in the page (``shown``)."""
    ctx, t = state.ctx, state.toggles
    assert ctx is not None  # drawn and edited only while a session is open
    calib = ctx.session.manifest.calibration
    h.real_mask.value, h.laser.value, h.centre.value = t.real_mask, t.laser, t.centre_line
    frame_key = (ctx.serial, ctx.version, res.frame)  # the instruction follows the alignment
    probe = replace(state.probe, compare=False)
    overlays = (t.real_mask, t.laser, t.centre_line, res.real_mask is not None)
    if shown.changed("camera", (frame_key, probe, overlays)):
        h.camera.image = render.camera_overlay(res.image, res.path_probs[0], calib, t, res.real_mask, res.scan,
                                                res.path_masks[0])
    if len(res.sources) > 1:
        if shown.changed("compare", (frame_key, replace(probe, source="route"), overlays)):
            order = [res.sources.index(s) for s in DIRECTIONS]
            tiles = [render.label(render.inset(render.camera_overlay(res.image, res.path_probs[k], calib, t,
                                                                     path=res.path_masks[k]),
                                               res.instructions[k]), res.sources[k]) for k in order]
            h.compare.image = render.stacked(tiles)
        h.compare.visible = True
    else:
        shown.forget("compare")
        h.compare.visible = False
    if shown.changed("instruction", (frame_key, replace(probe, variant=""))):
        h.instruction.image = instruction_view(ctx, res, state.probe.heading_deg)
    pose = ctx.pose_xyzyaw[res.frame]
    pins = [(ctx.pose_xyzyaw[p.frame, :2], ctx.rp.xy_m[p.route_index], p.kind) for p in state.edit.pins]
    centre = tuple(float(v) for v in res.instruction_center_xy_m)
    if shown.changed("map", (frame_key, tuple(state.edit.pins), centre)):
        h.map.image = canvas.view(pose[:2], MAP_WINDOW_M, MAP_PX, dtw_links(state, res.frame), pins,
                                  (pose[:2], float(pose[3])), res.instruction_center_xy_m,
                                  np.asarray(ctx.alignment.xy_m[res.frame]))
    h.metrics.content = metrics_markdown(res)
    if not state.playing and shown.changed("topview", (frame_key, probe)):  # (paused: playback stays light)
        top = seams.cost_map_top_view(res.cost_map, res.future_vehicle_xy_m, res.planned_vehicle_xy_m)
        h.topview.image = BLANK if top is None else top


def clear(h: Handles, shown: Shown) -> None:
    """No session open (or a broken one): blank views, not the previous drive's."""
    for view in (h.camera, h.instruction, h.map, h.topview):
        view.image = BLANK
    h.compare.visible = False
    h.metrics.content = ""
    for name in ("camera", "compare", "instruction", "map", "topview"):
        shown.forget(name)


def pct(v: float) -> str:
    """A share as the README writes it: percent, one decimal ('–' for NaN)."""
    return fmt(100.0 * v if v == v and v is not None else float("nan"), " %", 1)


def instruction_view(ctx: DriveContext, res: FrameResult, heading_offset_deg: float) -> np.ndarray:
    """The instruction as shown: upscaled, labelled, with a scale bar and a north arrow (the
    crop is heading-up: up is the aligned route heading plus the probe's heading offset)."""
    inst = res.instructions[0]
    big = render.upscale(inst, 192)
    extent_m = float(ctx.stages.renderer.config.extent_m)
    heading = float(np.asarray(ctx.alignment.heading_rad)[res.frame]) + np.radians(heading_offset_deg)
    marked = render.scale_and_north(big, extent_m / big.shape[0], np.pi / 2 - heading)
    return render.label(marked, res.sources[0])


def metrics_markdown(res: FrameResult) -> str:
    m = res.metrics
    p5 = float(np.exp(-m["nll_5m"])) if m["nll_5m"] == m["nll_5m"] else float("nan")
    p10 = float(np.exp(-m["nll_10m"])) if m["nll_10m"] == m["nll_10m"] else float("nan")
    timing = " · ".join(f"{k} {v:.1f}" for k, v in res.cpu_ms.items())
    failed = f"\n\n**No label metrics:** {res.label_error}" if res.label_error else ""
    return (
        "| IOU | cover_rate | dyaw | NLL 5 m (p) | NLL 10 m (p) | GPS error | instr. error |\n"
        "|---|---|---|---|---|---|---|\n"
        f"| {pct(m['iou'])} | {pct(m['cover_rate'])} | {fmt(m['dyaw_deg'], '°', 1)} | "
        f"{fmt(m['nll_5m'])} ({fmt(p5, '', 2)}) | {fmt(m['nll_10m'])} ({fmt(p10, '', 2)}) | "
        f"{fmt(m['gps_error_m'], ' m', 2)} | {fmt(m['instruction_error_m'], ' m', 2)} |\n\n"
        f"<small>compute CPU ms: {timing}</small>{failed}"
    )
