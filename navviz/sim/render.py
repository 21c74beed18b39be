"""One ray caster for camera and laser, so both sensors see the same geometry.

Rays hit the ground plane z = 0 (colour and class from the world raster) or the nearest
oriented box; camera rays that hit nothing show the sky. The compiled kernels take plain
arrays; ``render_camera`` and ``cast_laser`` wrap them with per-frame culling.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from navviz.session import classes as C
from navviz.sim.appearance import Appearance
from navviz.sim.boxes import Boxes
from navviz.sim.sensors import CameraModel, LaserModel
from navviz.sim.world import World

FOG_M = 260.0
CAMERA_RANGE_M = 160.0


@dataclass(frozen=True)
class CameraFrame:
    """A rendered image ``rgb (H, W, 3) uint8``, ``classes (H, W) uint8`` and ``instance (H, W)
    int32`` (0 = ground or sky), ``depth_m (H, W) float32`` along the ray (inf = sky)."""

    rgb: np.ndarray
    classes: np.ndarray
    instance: np.ndarray
    depth_m: np.ndarray


@dataclass(frozen=True)
class LaserFrame:
    """One scan: ``points_vehicle_m (M, 3) float32``, ``intensity (M,) uint8``, ``ring (M,) uint8``,
    and the truth per point: ``classes (M,) uint8``, ``instance (M,) int32`` (0 = ground)."""

    points_vehicle_m: np.ndarray
    intensity: np.ndarray
    ring: np.ndarray
    classes: np.ndarray
    instance: np.ndarray


@njit(cache=True, inline="always", error_model="numpy")
def _ray_box(px, py, pz, dx, dy, dz, cx, cy, z0, z1, hl, hw, c, s):
    """Entry distance of a ray into a yawed box and the entry face (0/1/2 axis, sign); inf if missed."""
    qx, qy = (px - cx) * c + (py - cy) * s, -(px - cx) * s + (py - cy) * c
    ex, ey = dx * c + dy * s, -dx * s + dy * c
    t0x, t1x = (-hl - qx) / ex, (hl - qx) / ex
    t0y, t1y = (-hw - qy) / ey, (hw - qy) / ey
    t0z, t1z = (z0 - pz) / dz, (z1 - pz) / dz
    nx, fx = min(t0x, t1x), max(t0x, t1x)
    ny, fy = min(t0y, t1y), max(t0y, t1y)
    nz, fz = min(t0z, t1z), max(t0z, t1z)
    tn = max(nx, ny, nz)
    tf = min(fx, fy, fz)
    if tn > tf or tn <= 1e-3:
        return np.inf, 0, 0.0
    if tn == nx:
        return tn, 0, -np.sign(ex)
    if tn == ny:
        return tn, 1, -np.sign(ey)
    return tn, 2, -np.sign(dz)


@njit(cache=True, inline="always")
def _ground_class(x, y, ground, x0, y0, res):
    col, row = int(np.floor((x - x0) / res)), int(np.floor((y - y0) / res))
    if 0 <= row < ground.shape[0] and 0 <= col < ground.shape[1]:
        return ground[row, col], row, col
    return np.uint8(5), row, col


@njit(cache=True, inline="always")
def _cls_rc(ground, row, col):
    if 0 <= row < ground.shape[0] and 0 <= col < ground.shape[1]:
        return ground[row, col]
    return np.uint8(5)


@njit(cache=True, inline="always")
def _ground_rgb(x, y, ground, x0, y0, res, pal):
    """Bilinear blend of the class colours of the four raster cells around (x, y): smooth edges up close."""
    fx, fy = (x - x0) / res - 0.5, (y - y0) / res - 0.5
    j, i = int(np.floor(fx)), int(np.floor(fy))
    wx, wy = fx - j, fy - i
    c00, c01 = _cls_rc(ground, i, j), _cls_rc(ground, i, j + 1)
    c10, c11 = _cls_rc(ground, i + 1, j), _cls_rc(ground, i + 1, j + 1)
    w00, w01, w10, w11 = (1 - wx) * (1 - wy), wx * (1 - wy), (1 - wx) * wy, wx * wy
    r = w00 * pal[c00, 0] + w01 * pal[c01, 0] + w10 * pal[c10, 0] + w11 * pal[c11, 0]
    g = w00 * pal[c00, 1] + w01 * pal[c01, 1] + w10 * pal[c10, 1] + w11 * pal[c11, 1]
    b = w00 * pal[c00, 2] + w01 * pal[c01, 2] + w10 * pal[c10, 2] + w11 * pal[c11, 2]
    return r, g, b


@njit(cache=True, parallel=True, error_model="numpy")
def _camera_kernel(rays, R, pos, ground, x0, y0, res, pal, fine, coarse, shadow, light, amp, sky_top, sky_hor, haze,
                   sun, bx, bz, bhl, bcs, bcls, binst, brgb, bbox, bnear, out_rgb, out_cls, out_inst, out_depth):
    H, W = rays.shape[0], rays.shape[1]
    nb = bx.shape[0]
    for v in prange(H):
        rows = np.empty(nb, np.int64)  # boxes whose screen rectangle spans this row
        m = 0
        for k in range(nb):
            if bbox[k, 2] <= v <= bbox[k, 3]:
                rows[m] = k
                m += 1
        for u in range(W):
            rx, ry, rz = rays[v, u, 0], rays[v, u, 1], rays[v, u, 2]
            dx = R[0, 0] * rx + R[0, 1] * ry + R[0, 2] * rz
            dy = R[1, 0] * rx + R[1, 1] * ry + R[1, 2] * rz
            dz = R[2, 0] * rx + R[2, 1] * ry + R[2, 2] * rz
            tg = -pos[2] / dz if dz < -1e-9 else np.inf
            best, hit, axis, sgn = tg, -1, 0, 0.0
            for kk in range(m):
                k = rows[kk]
                if bnear[k] >= best:
                    break  # boxes come nearest first: none further on can be hit before ``best``
                if bbox[k, 0] <= u <= bbox[k, 1]:
                    t, a, sg = _ray_box(pos[0], pos[1], pos[2], dx, dy, dz, bx[k, 0], bx[k, 1], bz[k, 0], bz[k, 1],
                                        bhl[k, 0], bhl[k, 1], bcs[k, 0], bcs[k, 1])
                    if t < best:
                        best, hit, axis, sgn = t, k, a, sg
            if hit >= 0:
                c, s = bcs[hit, 0], bcs[hit, 1]
                if axis == 0:
                    nx, ny, nz = sgn * c, sgn * s, 0.0
                elif axis == 1:
                    nx, ny, nz = -sgn * s, sgn * c, 0.0
                else:
                    nx, ny, nz = 0.0, 0.0, sgn
                lam = 0.55 + 0.45 * max(0.0, nx * sun[0] + ny * sun[1] + nz * sun[2])
                r, g, b = brgb[hit, 0] * lam, brgb[hit, 1] * lam, brgb[hit, 2] * lam
                cls, inst, t = bcls[hit], binst[hit], best
            elif tg < np.inf:
                x, y = pos[0] + tg * dx, pos[1] + tg * dy
                cls, row, col = _ground_class(x, y, ground, x0, y0, res)
                n = 0.6 * fine[row % fine.shape[0], col % fine.shape[1]]
                n += 0.4 * coarse[int(np.floor(y)) % coarse.shape[0], int(np.floor(x)) % coarse.shape[1]]
                si = int((y - y0) / 1.0)
                sj = int((x - x0) / 1.0)
                sh = shadow[si, sj] if 0 <= si < shadow.shape[0] and 0 <= sj < shadow.shape[1] else 1.0
                f = (1.0 + amp * n) * sh
                if tg < 25.0:
                    r, g, b = _ground_rgb(x, y, ground, x0, y0, res, pal)
                    r, g, b = r * f, g * f, b * f
                else:
                    r, g, b = pal[cls, 0] * f, pal[cls, 1] * f, pal[cls, 2] * f
                inst, t = 0, tg
            else:
                e = min(max(dz * 3.0, 0.0), 1.0)
                r = sky_hor[0] * (1 - e) + sky_top[0] * e
                g = sky_hor[1] * (1 - e) + sky_top[1] * e
                b = sky_hor[2] * (1 - e) + sky_top[2] * e
                out_rgb[v, u, 0], out_rgb[v, u, 1], out_rgb[v, u, 2] = int(255 * r), int(255 * g), int(255 * b)
                out_cls[v, u], out_inst[v, u], out_depth[v, u] = 13, 0, np.inf
                continue
            fog = np.exp(-t / 260.0)
            r = min(max((light * r) * fog + haze[0] * (1 - fog), 0.0), 1.0)
            g = min(max((light * g) * fog + haze[1] * (1 - fog), 0.0), 1.0)
            b = min(max((light * b) * fog + haze[2] * (1 - fog), 0.0), 1.0)
            out_rgb[v, u, 0], out_rgb[v, u, 1], out_rgb[v, u, 2] = int(255 * r), int(255 * g), int(255 * b)
            out_cls[v, u], out_inst[v, u], out_depth[v, u] = cls, inst, t


@njit(cache=True, parallel=True, error_model="numpy")
def _laser_kernel(rays, yaw, pos, ground, x0, y0, res, bx, bz, bhl, bcs, bcls, binst, baz, bnear, max_range,
                  out_t, out_cls, out_inst):
    A, Rn = rays.shape[0], rays.shape[1]
    c0, s0 = np.cos(yaw), np.sin(yaw)
    nb = bx.shape[0]
    for a in prange(A):
        az = np.arctan2(rays[a, 0, 1], rays[a, 0, 0]) + yaw
        cand = np.empty(nb, np.int64)  # boxes whose azimuth span holds this column
        m = 0
        for k in range(nb):
            d = (az - baz[k, 0] + np.pi) % (2 * np.pi) - np.pi
            if baz[k, 1] <= d <= baz[k, 2]:
                cand[m] = k
                m += 1
        for r in range(Rn):
            rx, ry, dz = rays[a, r, 0], rays[a, r, 1], rays[a, r, 2]
            dx, dy = c0 * rx - s0 * ry, s0 * rx + c0 * ry
            tg = -pos[2] / dz if dz < -1e-9 else np.inf
            best, hit = tg, -1
            for kk in range(m):
                k = cand[kk]
                if bnear[k] >= best:
                    break  # nearest first
                t, _, _ = _ray_box(pos[0], pos[1], pos[2], dx, dy, dz, bx[k, 0], bx[k, 1], bz[k, 0], bz[k, 1],
                                   bhl[k, 0], bhl[k, 1], bcs[k, 0], bcs[k, 1])
                if t < best:
                    best, hit = t, k
            if hit >= 0:
                out_t[a, r], out_cls[a, r], out_inst[a, r] = best, bcls[hit], binst[hit]
            elif tg < max_range:
                cls, _, _ = _ground_class(pos[0] + tg * dx, pos[1] + tg * dy, ground, x0, y0, res)
                out_t[a, r], out_cls[a, r], out_inst[a, r] = tg, cls, 0
            else:
                out_t[a, r], out_cls[a, r], out_inst[a, r] = np.inf, 0, 0


def _box_arrays(boxes: Boxes) -> tuple[np.ndarray, ...]:
    cs = np.stack([np.cos(boxes.yaw), np.sin(boxes.yaw)], 1)
    return (np.ascontiguousarray(boxes.center_xy, np.float64), np.ascontiguousarray(boxes.z_range, np.float64),
            np.ascontiguousarray(boxes.half_lw, np.float64), cs, boxes.cls.astype(np.uint8), boxes.instance.astype(np.int32))


def _subset(boxes: Boxes, keep: np.ndarray) -> Boxes:
    return Boxes(*(getattr(boxes, f)[keep] for f in ("center_xy", "z_range", "half_lw", "yaw", "cls", "instance", "rgb")))


def _near(boxes: Boxes, xy: np.ndarray, range_m: float) -> tuple[Boxes, np.ndarray]:
    """Boxes whose footprint circle comes within ``range_m`` of ``xy``, nearest first, and that
    distance (n,) (a lower bound on any ray's distance to the box)."""
    d = np.linalg.norm(boxes.center_xy - xy, axis=1) - np.hypot(boxes.half_lw[:, 0], boxes.half_lw[:, 1])
    order = np.argsort(d, kind="stable")
    order = order[d[order] < range_m]
    return _subset(boxes, order), np.maximum(d[order], 0.0)


def _corners_3d(boxes: Boxes) -> np.ndarray:
    """(n, 8, 3) corners in world metres."""
    xy = boxes.corners_xy()
    lo = np.concatenate([xy, np.repeat(boxes.z_range[:, None, :1], 4, 1)], -1)
    hi = np.concatenate([xy, np.repeat(boxes.z_range[:, None, 1:], 4, 1)], -1)
    return np.concatenate([lo, hi], 1)


_EDGES = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]])
NEAR_M = 0.05


def screen_bboxes(boxes: Boxes, T_world_camera: np.ndarray, K: np.ndarray, hw: tuple[int, int]) -> np.ndarray:
    """(n, 4) int32 pixel rectangles u0, u1, v0, v1 that contain each box (u0 > u1 if unseen).

    Boxes crossing the camera plane are clipped at NEAR_M: their rectangle covers the
    visible corners and the points where the edges cross that plane."""
    h, w = hw
    T = np.linalg.inv(T_world_camera)
    p = _corners_3d(boxes) @ T[:3, :3].T + T[:3, 3]
    a, b = p[:, _EDGES[:, 0]], p[:, _EDGES[:, 1]]
    za, zb = a[..., 2] - NEAR_M, b[..., 2] - NEAR_M
    cross = za * zb < 0
    t = np.where(cross, za / np.where(cross, za - zb, 1.0), 0.0)
    q = np.concatenate([p, a + t[..., None] * (b - a)], 1)
    ok = np.concatenate([p[..., 2] >= NEAR_M, cross], 1)
    z = np.where(ok, np.maximum(q[..., 2], NEAR_M), 1.0)
    u = K[0, 0] * q[..., 0] / z + K[0, 2]
    v = K[1, 1] * q[..., 1] / z + K[1, 2]
    big = 1e9
    box = np.stack([np.where(ok, u, big).min(1) - 1, np.where(ok, u, -big).max(1) + 1,
                    np.where(ok, v, big).min(1) - 1, np.where(ok, v, -big).max(1) + 1], 1)
    box = np.nan_to_num(box, nan=-big).clip(-2, max(h, w) + 2)
    none = ~ok.any(1)
    box[none] = [1, 0, 1, 0]
    return np.floor(box).astype(np.int32)


def render_camera(world: World, look: Appearance, boxes: Boxes, camera: CameraModel, T_world_vehicle: np.ndarray) -> CameraFrame:
    """Render the camera at vehicle pose ``T_world_vehicle (4, 4)`` seeing ``boxes`` (static + moving)."""
    T = T_world_vehicle @ camera.T_vehicle_camera
    near, dist = _near(boxes, T[:2, 3], CAMERA_RANGE_M)
    bb = screen_bboxes(near, T, camera.K, camera.image_hw)
    h, w = camera.image_hw
    seen = (bb[:, 0] <= bb[:, 1]) & (bb[:, 1] >= 0) & (bb[:, 0] < w) & (bb[:, 2] <= bb[:, 3]) & (bb[:, 3] >= 0) & (bb[:, 2] < h)
    near, bb, dist = _subset(near, seen), bb[seen], dist[seen]
    rgb, cls = np.zeros((h, w, 3), np.uint8), np.zeros((h, w), np.uint8)
    inst, depth = np.zeros((h, w), np.int32), np.zeros((h, w), np.float32)
    bx, bz, bhl, bcs, bcls, binst = _box_arrays(near)
    _camera_kernel(camera.rays_camera, T[:3, :3], T[:3, 3].copy(), world.ground_class, world.x0_y0[0], world.x0_y0[1],
                   world.res_m, look.ground_rgb, look.noise_fine, look.noise_coarse, look.shadow, look.light,
                   look.noise_amp, look.sky_top, look.sky_horizon, look.haze, look.sun, bx, bz, bhl, bcs, bcls, binst,
                   near.rgb.astype(np.float32), bb, dist, rgb, cls, inst, depth)
    return CameraFrame(rgb, cls, inst, depth)


def _azimuth_spans(boxes: Boxes, xy: np.ndarray) -> np.ndarray:
    """(n, 3) world azimuth of each box centre seen from ``xy`` and the span (min, max) of its corners."""
    d = boxes.corners_xy() - xy
    c = boxes.center_xy - xy
    az_c = np.arctan2(c[:, 1], c[:, 0])
    rel = (np.arctan2(d[..., 1], d[..., 0]) - az_c[:, None] + np.pi) % (2 * np.pi) - np.pi
    out = np.stack([az_c, rel.min(1) - 0.01, rel.max(1) + 0.01], 1)
    inside = np.linalg.norm(c, axis=1) < np.hypot(boxes.half_lw[:, 0], boxes.half_lw[:, 1]) + 0.5
    out[inside, 1:] = [-np.pi - 1, np.pi + 1]
    return out


INTENSITY = np.array([0, 18, 95, 35, 40, 12, 45, 22, 70, 60, 60, 30, 40, 0], np.float64)


def cast_laser(world: World, boxes: Boxes, laser: LaserModel, T_world_vehicle: np.ndarray, rng: np.random.Generator) -> LaserFrame:
    """One laser scan at vehicle pose ``T_world_vehicle``; range noise from ``rng``."""
    T = T_world_vehicle @ laser.T_vehicle_laser
    yaw = float(np.arctan2(T[1, 0], T[0, 0]))
    near, dist = _near(boxes, T[:2, 3], laser.max_range_m)
    A, R = laser.rays_laser.shape[:2]
    t, cls, inst = np.zeros((A, R)), np.zeros((A, R), np.uint8), np.zeros((A, R), np.int32)
    bx, bz, bhl, bcs, bcls, binst = _box_arrays(near)
    _laser_kernel(laser.rays_laser, yaw, T[:3, 3].copy(), world.ground_class, world.x0_y0[0], world.x0_y0[1], world.res_m,
                  bx, bz, bhl, bcs, bcls, binst, _azimuth_spans(near, T[:2, 3]), dist, laser.max_range_m, t, cls, inst)
    noise = rng.normal(0.0, laser.range_noise_m, t.shape)
    valid = t < laser.max_range_m
    r = (t + noise)[valid]
    pts_laser = laser.rays_laser[valid] * r[:, None]
    pts_vehicle = pts_laser @ laser.T_vehicle_laser[:3, :3].T + laser.T_vehicle_laser[:3, 3]
    k = cls[valid]
    inten = np.clip(INTENSITY[k] * (1 + 0.15 * rng.normal(size=len(k))) - 0.05 * r, 1, 255).astype(np.uint8)
    ring = np.broadcast_to(np.arange(R, dtype=np.uint8)[None], (A, R))[valid]
    return LaserFrame(pts_vehicle.astype(np.float32), inten, ring.copy(), k.copy(), inst[valid].copy())


__all__ = ["CameraFrame", "LaserFrame", "cast_laser", "render_camera", "screen_bboxes", "C"]
