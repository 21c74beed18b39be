"""Drive mode: the closed loop (``navviz.drive``) live in the page, in the open session's world.

"Start" builds a closed-loop run (``navviz.drive.loop.ClosedLoop``) in the world the open
session was simulated in (its world seed and layout; world 0 otherwise) with the chosen
model and GPS bias; "Step" drives one control step, "Play" drives until paused, the route's
end or the time limit. Each step takes the page's probing controls: a fake instruction and
the GPS offset act on the running vehicle (its instruction, and the planner's direction for a
fake). The panel shows what the vehicle sees, the predicted path tinted on it, the planner's
path, the instruction it was given, and where it is on the route.

Runs go on one worker thread per page; the callbacks only ask for work (viser runs them on
its own threads). A failure is shown in the panel, the page carries on.
"""

from __future__ import annotations

import logging
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any

import cv2
import numpy as np

from navviz.drive.config import BASELINES, DriveConfig
from navviz.drive.loop import ClosedLoop, one_thread
from navviz.frame import Predictors
from navviz.labels import project_vehicle_points
from navviz.ui.panels.common import from_user
from navviz.ui.render import PATH_RGB, side_by_side, tint, upscale
from navviz.ui.state import AppState

log = logging.getLogger(__name__)
DRIVE_IMAGE_HW = (157, 324)  # camera size in Drive mode (half the paper's): a step stays interactive
PLAN_RGB = (255, 200, 0)


@dataclass
class Run:
    """The page's closed-loop run and its counters (read by the panel, written by the worker)."""

    loop: ClosedLoop | None = None
    step: int = 0
    status: str = "not started"
    playing: bool = False
    interventions: int = 0
    lock: threading.Lock = field(default_factory=threading.Lock)


@dataclass
class Handles:
    model: Any
    bias: Any
    start: Any
    step: Any
    play: Any
    status: Any
    image: Any
    run: Run
    worker: ThreadPoolExecutor


def world_of(state: AppState) -> tuple[int, str]:
    """(world seed, layout) of the open session when it was simulated, else (0, grid-v1)."""
    ctx = state.ctx
    params = ctx.session.manifest.provenance.params if ctx is not None else {}
    try:
        return int(params.get("world_seed", 0)), str(params.get("layout", "grid-v1"))
    except (TypeError, ValueError):
        return 0, "grid-v1"


def build(client: Any, state: AppState, predictors: Predictors, order: int = 6) -> Handles:
    """The Drive mode folder; its worker starts runs and steps them."""
    gui = client.gui
    names = [n for n in predictors.names() if n not in ("geometric",)] + list(BASELINES)
    with gui.add_folder("Drive (closed loop)", order=order, expand_by_default=False):
        first = DriveConfig.model if DriveConfig.model in names else names[0]  # the closed loop's default
        model = gui.add_dropdown("Drive model", names, initial_value=first)
        bias = gui.add_number("GPS bias (m)", 2.5, step=0.5, min=0.0, max=10.0,
                              hint="drifting GPS bias, standard deviation per axis")
        start = gui.add_button("Start drive")
        step = gui.add_button("Step")
        play = gui.add_button("Play / pause")
        status = gui.add_markdown("not started")
        image = gui.add_image(np.zeros((8, 16, 3), np.uint8), label="drive view")
    h = Handles(model, bias, start, step, play, status, image, Run(), ThreadPoolExecutor(1, thread_name_prefix="navviz-drive"))

    @start.on_click
    @from_user
    def _(_: Any) -> None:
        h.worker.submit(_guarded, h, lambda: _start(h, state, predictors))

    @step.on_click
    @from_user
    def _(_: Any) -> None:
        h.run.playing = False
        h.worker.submit(_guarded, h, lambda: _advance(h, state, 1))

    @play.on_click
    @from_user
    def _(_: Any) -> None:
        h.run.playing = not h.run.playing
        if h.run.playing:
            h.worker.submit(_guarded, h, lambda: _play(h, state))

    return h


def stop(h: Handles) -> None:
    """Pause the run and let the worker go (the page is closing)."""
    h.run.playing = False
    h.worker.shutdown(wait=False, cancel_futures=True)


def _guarded(h: Handles, work: Any) -> None:
    """Run ``work``; any failure is shown in the panel (the worker thread must not die)."""
    try:
        work()
    except Exception as exc:  # shown, logged, and the page carries on
        log.exception("drive mode")
        h.run.playing = False
        h.run.status = f"error: {type(exc).__name__}: {exc}"
        h.status.content = h.run.status


def _start(h: Handles, state: AppState, predictors: Predictors) -> None:
    one_thread()
    seed, layout = world_of(state)
    model = str(h.model.value)
    bias = float(np.clip(float(h.bias.value), 0.0, 10.0))
    h.status.content = f"building world {seed} ({layout}) ..."
    cfg = DriveConfig(world_seed=seed, layout=layout, model=model, gps_bias_m=bias, image_hw=DRIVE_IMAGE_HW,
                      laser_azimuth_steps=900, rate_hz=5.0, max_s=300.0)
    loop = ClosedLoop(cfg, predictors)
    with h.run.lock:
        h.run.loop, h.run.step, h.run.status, h.run.interventions = loop, 0, "ready", 0
    h.status.content = f"world {seed} route `{cfg.route}`: {model}, GPS bias {bias:g} m. Press Step or Play."


def _advance(h: Handles, state: AppState, steps: int) -> bool:
    """Drive ``steps`` control steps with the page's probe; False when the run is over."""
    run = h.run
    with run.lock:
        loop = run.loop
        if loop is None:
            h.status.content = "press Start drive first"
            return False
        fp = state.probe.for_frame()
        loop.probe = replace(loop.probe, fake=fp.fake, offset=fp.offset)
        for _ in range(steps):
            if run.step >= int(loop.config.max_s * loop.config.rate_hz):
                run.status = "time limit"
                break
            st = loop.step(run.step, None)
            run.step += 1
            run.interventions += st.reset is not None
            if st.s_m >= loop.sim.end_s_m:
                run.status = "completed"
                break
            run.status = "driving" if st.reset is None else f"intervention: {st.reset}"
        _show(h, loop, st, run)
        return run.status not in ("completed", "time limit")


def _play(h: Handles, state: AppState) -> None:
    while h.run.playing and _advance(h, state, 1):
        pass
    h.run.playing = False


def _show(h: Handles, loop: ClosedLoop, st: Any, run: Run) -> None:
    """The panel's view of the latest step: camera + path + plan, and the instruction."""
    p = loop.last
    if p is None:
        return
    cam = tint(p.inputs.image, p.path_prob, PATH_RGB)
    if p.plan is not None and len(p.plan.xy_vehicle_m) > 1:
        xy = np.asarray(p.plan.xy_vehicle_m, float)
        uv, _, ok = project_vehicle_points(np.column_stack([xy, np.zeros(len(xy))]), loop.sim.calibration)
        if ok.sum() > 1:
            cv2.polylines(cam, [np.round(uv[ok]).astype(np.int32)], False, PLAN_RGB, 2)
    inst = cv2.resize(p.instruction.image, (cam.shape[0], cam.shape[0]), interpolation=cv2.INTER_AREA)
    h.image.image = upscale(side_by_side([cam, inst]), 300)
    done = 100.0 * (st.s_m - loop.config.start_m) / max(loop.sim.end_s_m - loop.config.start_m, 1e-6)
    fake = f", instruction {p.probe.fake}" if p.probe.fake else ""
    h.status.content = (f"step {run.step} ({run.step / loop.config.rate_hz:.1f} s): {run.status}{fake}; route "
                        f"{max(done, 0.0):.0f} %, speed {st.v_mps:.1f} m/s, GPS estimate off by "
                        f"{p.gps_error_m:.1f} m, interventions {run.interventions}")
