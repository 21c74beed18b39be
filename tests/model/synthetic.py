"""Tiny synthetic (image, instruction, path) samples where the path follows the instruction."""

from __future__ import annotations

import cv2
import numpy as np

from navviz.model import SampleArrays


def synthetic_samples(n: int = 24, hw: tuple[int, int] = (32, 64), seed: int = 0) -> SampleArrays:
    """A grey road on green; the instruction's red line bends left, right or goes straight,
    and the path mask is the road band bending the same way."""
    rng = np.random.default_rng(seed)
    h, w = hw
    images = np.empty((n, h, w, 3), np.uint8)
    instructions = np.empty_like(images)
    masks = np.zeros((n, h, w), np.uint8)
    for k in range(n):
        turn = int(rng.integers(-1, 2))  # -1 left, 0 straight, 1 right
        img = np.full((h, w, 3), (40, 120, 40), np.uint8)
        cx = w // 2 + int(rng.integers(-w // 8, w // 8 + 1))
        end = (cx + turn * w // 3, h // 4)
        cv2.line(img, (cx, h - 1), (cx, h // 2), (128, 128, 128), max(2, w // 8))
        cv2.line(img, (cx, h // 2), end, (128, 128, 128), max(2, w // 8))
        img = np.clip(img + rng.normal(0, 8, img.shape), 0, 255).astype(np.uint8)
        m = np.zeros((h, w), np.uint8)
        cv2.line(m, (cx, h - 1), (cx, h // 2), 1, max(2, w // 10))
        cv2.line(m, (cx, h // 2), end, 1, max(2, w // 10))
        ins = np.full((h, w, 3), 235, np.uint8)
        cv2.line(ins, (w // 2, h - 1), (w // 2, h // 2), (220, 30, 30), 3)
        cv2.line(ins, (w // 2, h // 2), (w // 2 + turn * w // 3, 0), (220, 30, 30), 3)
        images[k], instructions[k], masks[k] = img, ins, m
    return SampleArrays(images, instructions, masks)
