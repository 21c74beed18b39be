"""The route editor panel: draw the route on the map (the 3D ground, or the whole map seen
from above), snap to roads, see heading labels, undo / redo, save with re-alignment,
import GPX / GeoJSON (viser's upload button), download route and alignment.

The draft route is drawn in the scene under ``/route_edit``, a frame posed at the inverse
of the current vehicle pose so its children are in world metres; beside the ground map
around the vehicle, ``/route_edit/map`` lays the whole map flat (clickable). All of it shows,
and follows the frame, only while editing: otherwise a redraw sends nothing for it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from navviz.errors import NavvizError
from navviz.geometry import T_world_vehicle
from navviz.maps.geodesy import enu_to_lat_lon
from navviz.maps.routefile import straight_runs
from navviz.maps.routeio import gpx_text
from navviz.route.drawn import RouteConflict
from navviz.session import Session
from navviz.ui import route_edit
from navviz.ui.panels.common import from_user
from navviz.ui.panels.scene import GROUND_Z
from navviz.ui.state import AppState

DRAFT_RGB, POINT_RGB, SELECTED_RGB = (255, 0, 160), (120, 0, 90), (255, 200, 0)
MAP_TEXTURE_MAX_PX = 2048


@dataclass
class Hooks:
    """What the panel needs from the page: the draft, and what to do after a save."""

    draft: Callable[[], route_edit.RouteDraft | None]
    after_save: Callable[[], None]


@dataclass
class Handles:
    enabled: Any
    mode: Any
    snap: Any
    top_view: Any
    undo: Any
    redo: Any
    save: Any
    reload: Any
    download_route: Any
    download_alignment: Any
    upload: Any
    info: Any
    frame: Any
    line: Any
    points: Any
    selected: Any
    whole_map: Any = None
    on_click_world: Callable[[float, float], None] | None = None  # whole-map clicks (vehicle metres)
    labels: list = field(default_factory=list)
    shown: tuple = ()  # (draft version, serial) last drawn in the scene
    pushed: dict = field(default_factory=dict)  # what the page shows now, so a redraw sends only changes
    map_of: int = -1  # the session serial the whole-map texture was made for


def _segments(xy: np.ndarray, z: float) -> np.ndarray:
    if len(xy) < 2:
        return np.zeros((1, 2, 3), np.float32)
    p = np.c_[xy, np.full(len(xy), z)].astype(np.float32)
    return np.stack([p[:-1], p[1:]], axis=1)


def build(client: Any, state: AppState, hooks: Hooks, on_click_world: Callable[[float, float], None]) -> Handles:
    gui, sc = client.gui, client.scene
    with gui.add_folder("Route editor", order=4, expand_by_default=True):
        enabled = gui.add_checkbox("Edit route by clicking", False,
                                   hint="clicks on the 3D ground / map edit the route instead of the alignment")
        mode = gui.add_dropdown("Route click", route_edit.MODES, initial_value=route_edit.MODES[0])
        snap = gui.add_checkbox("Snap to road graph", True, hint="only where the map has a road graph (OSM maps)")
        top = gui.add_button("View from above (2D map)")
        undo = gui.add_button("Undo route edit")
        redo = gui.add_button("Redo route edit")
        save = gui.add_button("Save route + re-align")
        reload = gui.add_button("Re-read the saved route")
        up = gui.add_upload_button("Import GPX / GeoJSON", mime_type="*/*")
        dl_route = gui.add_button("Download route (GPX)")
        dl_al = gui.add_button("Download alignment (JSON)")
        info = gui.add_markdown("")
    frame = sc.add_frame("/route_edit", show_axes=False, visible=False)
    line = sc.add_line_segments("/route_edit/line", _segments(np.zeros((0, 2)), 0), DRAFT_RGB, thickness=0.35)
    points = sc.add_point_cloud("/route_edit/points", np.zeros((1, 3), np.float32), POINT_RGB, point_size=1.4)
    selected = sc.add_point_cloud("/route_edit/selected", np.zeros((1, 3), np.float32), SELECTED_RGB, point_size=2.2,
                                  visible=False)
    h = Handles(enabled, mode, snap, top, undo, redo, save, reload, dl_route, dl_al, up, info, frame, line, points,
                selected)

    def act(fn: Callable[[route_edit.RouteDraft], Any]) -> Callable[[Any], None]:
        def cb(event: Any) -> None:
            d = hooks.draft()
            if d is None:
                return
            try:
                with state.lock:
                    fn(d)
                    d.version += 1
            except NavvizError as exc:
                with state.lock:
                    d.message = f"**not done:** {exc}"
                if event.client is not None:
                    event.client.add_notification("Route editor", str(exc), color="red", auto_close_seconds=10)
            state.set()
        return cb

    enabled.on_update(from_user(act(lambda d: setattr(d, "enabled", bool(enabled.value)))))
    mode.on_update(from_user(act(lambda d: setattr(d, "mode", str(mode.value)))))
    snap.on_update(from_user(act(lambda d: setattr(d, "snap", bool(snap.value)))))
    undo.on_click(act(lambda d: d.step_back()))
    redo.on_click(act(lambda d: d.step_back(forward=True)))
    reload.on_click(act(lambda d: _reload(state, d)))

    @top.on_click
    def _(event: Any) -> None:
        cam = event.client.camera if event.client is not None else client.camera
        cam.position = (-0.5, 0.0, 90.0)  # straight down, forward up the screen
        cam.look_at = (0.0, 0.0, 0.0)  # after the position: setting it moves look_at along

    @save.on_click
    def _(event: Any) -> None:
        ok, msg = save_draft(state, hooks)
        if ok:
            hooks.after_save()
        if event.client is not None:
            event.client.add_notification("Route saved" if ok else "Route not saved", msg,
                                          color="green" if ok else "red", auto_close_seconds=10 if ok else None)
        state.set()

    @up.on_upload
    def _(event: Any) -> None:
        f, ctx = up.value, state.ctx
        if ctx is None:
            return
        act(lambda d: d.import_file(f.name, f.content, ctx.session))(event)

    @dl_route.on_click
    def _(event: Any) -> None:
        d, ctx = hooks.draft(), state.ctx
        if d is None or ctx is None or event.client is None:
            return
        ll = enu_to_lat_lon(d.points_xy_m, ctx.session.manifest.georef.origin_lat_lon)
        event.client.send_file_download(f"{ctx.session.name}_route.gpx", gpx_text(ll, ctx.session.name).encode())

    @dl_al.on_click
    def _(event: Any) -> None:
        ctx = state.ctx
        if ctx is not None and event.client is not None:
            event.client.send_file_download(f"{ctx.session.name}_alignment.json", route_edit.alignment_json(ctx.session))

    h.on_click_world = on_click_world
    return h


def _reload(state: AppState, d: route_edit.RouteDraft) -> None:
    if state.ctx is None:
        return
    fresh = route_edit.RouteDraft.of_session(Session.open(state.ctx.session.folder))
    d.points_xy_m, d.revision, d.selected, d.dirty = fresh.points_xy_m, fresh.revision, None, False
    d.undo.clear()
    d.redo.clear()
    d.message = f"reloaded route revision {fresh.revision}"


def save_draft(state: AppState, hooks: Hooks) -> tuple[bool, str]:
    """Save the draft and re-align; (False, why) on a conflict or a bad route."""
    d, ctx = hooks.draft(), state.ctx
    if d is None or ctx is None:
        return False, "no session open"
    with state.lock:
        try:
            route_edit.save(d, ctx.session, tuple(state.edit.pins), ctx.alignment.settings)
        except RouteConflict as exc:
            d.message = f"**NOT saved, conflict:** {exc}"
            return False, str(exc)
        except NavvizError as exc:
            d.message = f"**NOT saved:** {exc}"
            return False, str(exc)
        return True, d.message


def ground_click(state: AppState, draft: route_edit.RouteDraft, x_m: float, y_m: float) -> None:
    """A click on the ground (vehicle-frame metres) while editing: apply the route mode there."""
    with state.lock:
        ctx = state.ctx
        if ctx is None:
            return
        xy = (T_world_vehicle(*ctx.pose_xyzyaw[state.frame]) @ np.array([x_m, y_m, 0.0, 1.0]))[:2]
        draft.click(xy)
    state.set()


def _whole_map(client: Any, h: Handles, ctx: Any) -> None:
    """Lay the whole map flat in world metres under ``/route_edit`` (made once per session)."""
    img = ctx.session.map_image
    georef = ctx.session.manifest.georef
    hgt, wid = img.shape[:2]
    k = min(1.0, MAP_TEXTURE_MAX_PX / max(hgt, wid))
    tex = cv2.resize(img, (int(wid * k), int(hgt * k)), interpolation=cv2.INTER_AREA) if k < 1 else img
    # viser lays an image's rows along +y (a three.js plane turned by pi about x); a map's
    # rows run north to south (-y): flip them, or the map shows mirrored north-south
    tex = np.ascontiguousarray(tex[::-1])
    centre = georef.px_to_world(np.array([[wid / 2, hgt / 2]]))[0]
    mpp = georef.metres_per_px
    if h.whole_map is not None:
        h.whole_map.remove()
    h.whole_map = client.scene.add_image("/route_edit/map", tex, wid * mpp, hgt * mpp,
                                         position=(float(centre[0]), float(centre[1]), GROUND_Z - 0.02),
                                         visible=False, receive_shadow=False, cast_shadow=False)
    cb = h.on_click_world
    if cb is None:
        return

    @h.whole_map.on_click
    def _(event: Any) -> None:
        o, dr = np.asarray(event.ray_origin), np.asarray(event.ray_direction)
        if abs(dr[2]) > 1e-9:
            t = (GROUND_Z - o[2]) / dr[2]
            cb(float(o[0] + t * dr[0]), float(o[1] + t * dr[1]))


def update(client: Any, h: Handles, state: AppState, draft: route_edit.RouteDraft | None) -> None:
    """Push the draft: info text, and (when it changed) the scene nodes."""
    ctx = state.ctx
    if ctx is None or draft is None:
        if _changed(h, "info", ""):
            h.info.content = ""
        return
    if draft.enabled and h.map_of != ctx.serial:  # the whole map's texture, sent once editing starts
        _whole_map(client, h, ctx)
        h.map_of = ctx.serial
        h.pushed.pop("switches", None)
    if _changed(h, "visible", draft.enabled):
        h.frame.visible = draft.enabled  # the draft shows while editing (no scene traffic otherwise)
    if draft.enabled and _changed(h, "pose", (ctx.serial, state.frame)):
        T_vw = np.linalg.inv(T_world_vehicle(*ctx.pose_xyzyaw[state.frame]))
        yaw = float(np.arctan2(T_vw[1, 0], T_vw[0, 0]))
        h.frame.position = tuple(float(v) for v in T_vw[:3, 3])
        h.frame.wxyz = (float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2)))
    if _changed(h, "switches", (draft.enabled, draft.mode, draft.snap, ctx.serial)):
        h.enabled.value, h.mode.value, h.snap.value = draft.enabled, draft.mode, draft.snap
        if h.whole_map is not None:
            h.whole_map.visible = draft.enabled
    if draft.enabled and h.shown != (draft.version, ctx.serial):
        _draw_draft(client, h, draft)
        h.shown = (draft.version, ctx.serial)
    pts = draft.points_xy_m
    graph = "road graph: yes (snapping)" if draft.graph is not None and draft.snap else (
        "road graph: yes (snapping off)" if draft.graph is not None else "road graph: none (raster map)")
    sel = "" if draft.selected is None else f" · selected point **{draft.selected}**"
    rev = f"route revision {draft.revision}" + (" · **unsaved route edits**" if draft.dirty else "")
    info = (f"**{len(pts)} points**{sel} · {rev} · undo {len(draft.undo)} / redo {len(draft.redo)}\n\n"
            f"{draft.heading_text()}\n\n{graph}\n\n{draft.message}")
    if _changed(h, "info", info):
        h.info.content = info


def _changed(h: Handles, key: str, value: Any) -> bool:
    """True (and remembered) when ``value`` differs from what was last pushed under ``key``."""
    if h.pushed.get(key) == value:
        return False
    h.pushed[key] = value
    return True


def _draw_draft(client: Any, h: Handles, draft: route_edit.RouteDraft) -> None:
    pts = draft.points_xy_m
    seg = _segments(pts, 0.12)
    h.line.colors = np.broadcast_to(np.array(DRAFT_RGB, np.uint8), seg.shape).copy()
    h.line.points = seg
    p3 = np.c_[pts, np.full(len(pts), 0.15)].astype(np.float32) if len(pts) else np.zeros((1, 3), np.float32)
    h.points.points = p3
    h.points.colors = np.broadcast_to(np.array(POINT_RGB, np.uint8), p3.shape).copy()
    if draft.selected is not None and draft.selected < len(pts):
        h.selected.points = p3[draft.selected:draft.selected + 1]
        h.selected.visible = True
    else:
        h.selected.visible = False
    for lab in h.labels:
        lab.remove()
    h.labels = []
    if len(pts) >= 2:
        for k, lab in enumerate(straight_runs(pts)):
            mid = pts[lab.start:lab.end + 1].mean(axis=0)
            h.labels.append(client.scene.add_label(f"/route_edit/heading_{k}", route_edit.compass(lab.heading_rad),
                                                   position=(float(mid[0]), float(mid[1]), 1.5)))
