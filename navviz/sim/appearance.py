"""How the campus looks on one drive: colours, light, sun, texture noise and shadow patches.

Everything here is drawn from the drive seed, so the same world looks different on every
drive and a model cannot learn one colour of road.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from navviz.session import classes as C
from navviz.sim.world import World

BASE_GROUND_RGB = {
    C.ROAD: (0.36, 0.36, 0.37), C.LANE_MARKING: (0.88, 0.88, 0.85), C.SIDEWALK: (0.66, 0.64, 0.60),
    C.CURB: (0.74, 0.73, 0.71), C.GRASS: (0.30, 0.46, 0.20),
}
SHADOW_CELL_M = 1.0


@dataclass(frozen=True)
class Appearance:
    """Per-drive look. ``ground_rgb (16, 3) float32`` 0..1 by class id; ``light`` global gain;
    ``sun (3,)`` unit vector towards the sun; ``noise_fine (T, T)`` / ``noise_coarse (T, T)``
    float32 in about [-1, 1], texels of the ground raster and of 1 m; ``shadow (H, W) float32``
    multiplier on SHADOW_CELL_M cells aligned with the world raster; sky and haze colours."""

    ground_rgb: np.ndarray
    light: float
    sun: np.ndarray
    noise_amp: float
    noise_fine: np.ndarray
    noise_coarse: np.ndarray
    shadow: np.ndarray
    sky_top: np.ndarray
    sky_horizon: np.ndarray
    haze: np.ndarray


def _smooth_noise(rng: np.random.Generator, size: int, blur_px: float) -> np.ndarray:
    """Periodic (tileable) Gaussian-filtered noise (size, size) float32 scaled to [-1, 1]."""
    f = np.fft.fftfreq(size)
    g = np.exp(-2 * (np.pi * blur_px) ** 2 * (f[:, None] ** 2 + f[None, :] ** 2))
    n = np.real(np.fft.ifft2(np.fft.fft2(rng.normal(0, 1, (size, size))) * g))
    return (n / (np.abs(n).max() + 1e-9)).astype(np.float32)


def make_appearance(world: World, drive_seed: int, shadows: bool = True) -> Appearance:
    """The look of drive ``drive_seed`` in ``world``."""
    rng = np.random.default_rng([drive_seed, 7])
    pal = np.full((16, 3), 0.5, np.float32)
    for cls, rgb in BASE_GROUND_RGB.items():
        tint = rng.normal(0, 0.04, 3) + rng.normal(0, 0.05)
        pal[cls] = np.clip(np.asarray(rgb) * (1 + tint), 0.02, 1.0)
    elev = rng.uniform(np.radians(20), np.radians(65))
    az = rng.uniform(-np.pi, np.pi)
    sun = np.array([np.cos(elev) * np.cos(az), np.cos(elev) * np.sin(az), np.sin(elev)])
    h, w = world.ground_class.shape
    sh_shape = (int(h * world.res_m / SHADOW_CELL_M) + 2, int(w * world.res_m / SHADOW_CELL_M) + 2)
    shadow: np.ndarray = np.ones(sh_shape, np.float32)
    if shadows:
        field: np.ndarray = cv2.GaussianBlur(rng.normal(0, 1, sh_shape).astype(np.float32), (0, 0), rng.uniform(2.0, 5.0))
        field /= field.std() + 1e-6
        depth = rng.uniform(0.35, 0.65)
        shadow = np.where(field > rng.uniform(0.6, 1.4), 1.0 - depth, 1.0).astype(np.float32)
        shadow = cv2.GaussianBlur(shadow, (0, 0), 0.7)
    overcast = rng.random()
    sky_top = np.clip(np.array([0.35, 0.55, 0.85]) * (1 - overcast) + np.array([0.7, 0.72, 0.75]) * overcast, 0, 1)
    return Appearance(
        ground_rgb=pal, light=float(rng.uniform(0.65, 1.2)), sun=sun.astype(np.float64),
        noise_amp=float(rng.uniform(0.06, 0.2)), noise_fine=_smooth_noise(rng, 256, 0.8),
        noise_coarse=_smooth_noise(rng, 128, 2.0), shadow=shadow,
        sky_top=sky_top.astype(np.float32), sky_horizon=np.array([0.85, 0.88, 0.9], np.float32) * float(rng.uniform(0.9, 1.0)),
        haze=np.array([0.75, 0.78, 0.8], np.float32),
    )
