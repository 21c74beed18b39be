"""What the user sees, measured inside the page (imported by bench_ui.py): when a new camera
image is *painted*, not when the server pushed it.

A script in the tab stamps (``performance.now()``) every pointer press and, for every camera
image (the page's image of the camera's size) that finishes loading, the next animation
frame after it: the frame in which the browser paints it. From these:

- click -> new image painted: a press on "step ▶" to the first camera image painted after it;
- click -> 3D scene drawn (``install_early`` only): to the end of the first animation frame
  after the first batch of 3D scene updates that reached the page after the press;
- painted images per second during playback, beside the frames the server drew.
"""

from __future__ import annotations

import time

import numpy as np

_HOOK = """([w, h]) => {
  if (window.__nv) return;
  window.__nv = {presses: [], painted: [], scene: []};
  document.addEventListener('pointerdown', () => window.__nv.presses.push(performance.now()), true);
  // a batch of messages that updates the 3D scene: stamp the end of the animation frame that
  // renders it (the task after that frame's callbacks). Only when installed before the page
  // made its websocket worker (install_early).
  const W0 = window.Worker;
  window.Worker = function (...a) {
    const wk = new W0(...a);
    wk.addEventListener('message', (ev) => {
      const d = ev.data;
      if (d && d.type === 'message_batch' && d.messages.some((m) => m.type === 'SceneNodeUpdateMessage'))
        requestAnimationFrame(() => setTimeout(() => window.__nv.scene.push(performance.now()), 0));
    });
    return wk;
  };
  window.Worker.prototype = W0.prototype;
  document.addEventListener('load', (e) => {
    const t = e.target;
    if (t.tagName === 'IMG' && t.naturalWidth === w && t.naturalHeight === h)
      requestAnimationFrame(() => window.__nv.painted.push(performance.now()));
  }, true);
}"""


def install(pg, image_hw: tuple[int, int]) -> None:  # noqa: ANN001
    """Start stamping presses and painted camera images in the tab."""
    pg.evaluate(_HOOK, [int(image_hw[1]), int(image_hw[0])])


def install_early(pg, image_hw: tuple[int, int]) -> None:  # noqa: ANN001
    """Stamp from the page's first script on (before ``goto``): the first paints count too."""
    w, h = int(image_hw[1]), int(image_hw[0])
    pg.add_init_script(f"({_HOOK})([{w}, {h}])")


def wait_quiet(pg, quiet_ms: float = 400.0, timeout_ms: float = 60_000) -> None:  # noqa: ANN001
    """Wait (on the page's own clock) until no camera image was painted for ``quiet_ms``."""
    pg.wait_for_function("q => performance.now() - (window.__nv.painted.at(-1) ?? 0) > q", arg=quiet_ms,
                         timeout=timeout_ms, polling=100)


def _painted(pg) -> list[float]:  # noqa: ANN001
    return list(pg.evaluate("() => window.__nv.painted"))


def _rewind_if_near_end(page, frames_needed: int) -> None:  # noqa: ANN001
    """Move back so ``frames_needed`` frames lie ahead: "step" on the last frame changes nothing."""
    last = page.state.ctx.session.num_frames - 1
    if page.state.frame + frames_needed > last:
        page.state.set(frame=max(0, last - frames_needed))  # (the bench's own position, not a user action)
        assert page.refresher.wait_drawn(page.state.revision, 60)


def click_to_paint(pg, page, n: int, timeout_s: float = 30.0) -> list[float]:  # noqa: ANN001
    """Press "step ▶" ``n`` times; ms from each press to the first camera image painted after it."""
    out = []
    button = pg.get_by_role("button", name="step ▶")
    _rewind_if_near_end(page, n + 1)
    for k in range(n):
        pressed = len(pg.evaluate("() => window.__nv.presses"))
        button.click()
        t0 = time.time()
        while time.time() - t0 < timeout_s:
            presses = pg.evaluate("() => window.__nv.presses")
            if len(presses) > pressed:
                after = [t for t in _painted(pg) if t > presses[pressed]]
                if after:
                    out.append(after[0] - presses[pressed])
                    break
            time.sleep(0.01)
        else:
            raise RuntimeError(f"press {k + 1} of 'step' at frame {page.state.frame}: no camera image "
                               f"painted within {timeout_s:.0f} s")
        assert page.refresher.wait_drawn(page.state.revision, 60)
        time.sleep(0.15)  # let the page settle between presses
    return out


def play_for(pg, page, seconds: float) -> float:  # noqa: ANN001
    """Press Play, wait ``seconds`` or until the drive ends, then Pause (if still playing);
    the seconds it played, counted from the press."""
    t0 = time.time()
    pg.get_by_role("button", name="Play").click()
    while not page.state.playing and time.time() - t0 < 5.0:  # the click reaches the server
        time.sleep(0.01)
    while page.state.playing and time.time() - t0 < seconds:  # a short drive ends first
        time.sleep(0.02)
    dt = time.time() - t0
    if page.state.playing:
        pg.get_by_role("button", name="Pause").click()
    return dt


def playback_rates(pg, page, speed: str, seconds: float) -> tuple[float, float]:  # noqa: ANN001
    """(camera images painted per second, frames the server drew per second) while playing at ``speed``
    (above navviz.ui.state.MAX_PUSH_HZ frames a second, playback draws every k-th frame). Timing
    stops early when the drive ends."""
    from uihelpers import choose

    choose(pg, "Speed", speed)
    page.state.set(frame=0)  # the whole drive ahead (the bench's own position, not a user action)
    assert page.refresher.wait_drawn(page.state.revision, 60)
    n0, k0 = page.meter.frames_played, len(_painted(pg))
    dt = play_for(pg, page, seconds)
    painted = len(_painted(pg)) - k0
    server = page.meter.frames_played - n0
    assert page.refresher.wait_drawn(page.state.revision, 60)
    return painted / dt, server / dt


def report(pg, page, steps: int = 20, seconds: float = 8.0) -> list[str]:  # noqa: ANN001
    """The in-page figures as printable lines (camera hook installed here)."""
    install(pg, page.state.ctx.session.manifest.calibration.image_hw)
    lat = click_to_paint(pg, page, steps)
    lines = [f"in the page: click 'step' -> new camera image painted p50 {np.percentile(lat, 50):.0f} ms, "
             f"p90 {np.percentile(lat, 90):.0f} ms ({len(lat)} presses; target p50 <= 150 ms)"]
    for speed in ("1x", "2x", "4x"):
        painted, server = playback_rates(pg, page, speed, seconds)
        lines.append(f"in the page: playback {speed}: {painted:.1f} images painted/s, server drew {server:.1f} "
                     f"frames/s (target >= 10 painted/s at 1x)")
    return lines
