"""Resizing and scaling shared by the dataset and the predictor, so both see the same input.

Network inputs are ``(6, H, W) float32`` in [-1, 1]: the RGB camera image and the RGB
instruction, each resized to the network's ``input_hw`` (the square instruction is stretched
to the image's aspect, as pix2pix resizes both sides of an aligned pair to one size).
"""

from __future__ import annotations

import cv2
import numpy as np

from navviz.errors import NavvizError


class InputError(NavvizError):
    """An image, instruction or mask has the wrong shape or dtype."""


def check_rgb(arr: np.ndarray, what: str) -> None:
    """Refuse anything but an (H, W, 3) uint8 array."""
    if not isinstance(arr, np.ndarray) or arr.ndim != 3 or arr.shape[2] != 3 or arr.dtype != np.uint8:
        shape = getattr(arr, "shape", None)
        dtype = getattr(arr, "dtype", type(arr).__name__)
        raise InputError(f"{what}: expected an (H, W, 3) uint8 RGB array, got shape {shape} dtype {dtype}")


def resize_rgb(image: np.ndarray, hw: tuple[int, int]) -> np.ndarray:
    """(h, w, 3) uint8 -> (H, W, 3) uint8; area filter when shrinking, linear when growing."""
    if image.shape[:2] == tuple(hw):
        return np.ascontiguousarray(image)
    shrink = image.shape[0] >= hw[0] and image.shape[1] >= hw[1]
    interp = cv2.INTER_AREA if shrink else cv2.INTER_LINEAR
    return cv2.resize(np.ascontiguousarray(image), (hw[1], hw[0]), interpolation=interp)


def resize_mask(mask: np.ndarray, hw: tuple[int, int]) -> np.ndarray:
    """(h, w) bool/uint8 -> (H, W) uint8 in {0, 1}: pixels more than half covered by the mask."""
    m: np.ndarray = (np.asarray(mask) > 0).astype(np.float32)
    if m.shape != tuple(hw):
        m = cv2.resize(m, (hw[1], hw[0]), interpolation=cv2.INTER_AREA)
    return (m >= 0.5).astype(np.uint8)


def upsample_prob(prob: np.ndarray, hw: tuple[int, int]) -> np.ndarray:
    """(h, w) network-size probability -> (H, W) float32 in [0, 1] at image size (bilinear)."""
    if prob.shape != tuple(hw):
        prob = cv2.resize(np.ascontiguousarray(prob, np.float32), (hw[1], hw[0]), interpolation=cv2.INTER_LINEAR)
    return np.clip(prob, 0.0, 1.0).astype(np.float32)


def to_unit_range(rgb_u8: np.ndarray) -> np.ndarray:
    """(..., H, W, 3) uint8 -> (..., 3, H, W) float32 in [-1, 1]."""
    x = rgb_u8.astype(np.float32) * (2.0 / 255.0) - 1.0
    return np.moveaxis(x, -1, -3)


def network_input(image_u8: np.ndarray, instruction_u8: np.ndarray) -> np.ndarray:
    """Two (H, W, 3) uint8 arrays already at the input size -> (6, H, W) float32 in [-1, 1]."""
    return np.concatenate([to_unit_range(image_u8), to_unit_range(instruction_u8)], axis=-3)


def shift_vertical(arr: np.ndarray, dy_px: int, replicate: bool = True) -> np.ndarray:
    """Shift an (H, W, ...) array down by ``dy_px`` (up if negative), keeping its size; the
    uncovered rows repeat the edge row (``replicate``) or are 0."""
    return np.swapaxes(shift_horizontal(np.swapaxes(arr, 0, 1), dy_px, replicate), 0, 1)


def shift_horizontal(arr: np.ndarray, dx_px: int, replicate: bool = True) -> np.ndarray:
    """Shift an (H, W, ...) array right by ``dx_px`` (left if negative), keeping its size.

    This is a horizontal crop of a padded copy: the uncovered columns repeat the edge
    column (``replicate``) or are 0 (for masks: no path label there).
    """
    if dx_px == 0:
        return arr
    w = arr.shape[1]
    d = int(np.clip(dx_px, -w, w))
    out = np.empty_like(arr)
    if d > 0:
        out[:, d:] = arr[:, : w - d]
        out[:, :d] = arr[:, :1] if replicate else 0
    else:
        out[:, : w + d] = arr[:, -d:]
        out[:, w + d:] = arr[:, -1:] if replicate else 0
    return out
