"""Inference: (camera image, instruction) -> path probability at the image's resolution.

The generator runs in eval mode (BatchNorm with its running statistics) and, unless the
checkpoint's ``GeneratorConfig.dropout_at_inference`` says otherwise, with dropout off:
pix2pix keeps dropout on at test time ("we ran the generator net exactly as in
training"), which makes every call a different sample; the UI needs the same answer for the
same input, so navviz's default is deterministic. A lock serialises the forward, so one
``Predictor`` can be shared by UI callback threads.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import torch
from torch import nn

from navviz.model.checkpoint import CheckpointInfo, load_networks
from navviz.model.networks import UnetGenerator
from navviz.model.preprocess import InputError, check_rgb, network_input, resize_rgb


class Predictor:
    """A loaded generator. Build with ``Predictor.load(path)`` or ``Predictor(generator)``."""

    def __init__(self, generator: UnetGenerator, info: CheckpointInfo | None = None,
                 dropout: bool | None = None) -> None:
        self.generator = generator.eval()
        self.info = info
        self.cfg = generator.cfg
        use_dropout = self.cfg.dropout_at_inference if dropout is None else dropout
        for m in generator.modules():
            if isinstance(m, nn.Dropout):
                m.train(use_dropout)
        self._lock = threading.Lock()

    @classmethod
    def load(cls, path: Path | str, dropout: bool | None = None) -> Predictor:
        """Load a checkpoint (full or generator-only); no flags needed, the config is inside."""
        gen, _, info = load_networks(path)
        return cls(gen, info, dropout)

    @property
    def input_hw(self) -> tuple[int, int]:
        return self.cfg.input_hw

    def predict(self, image: np.ndarray, instruction: np.ndarray) -> np.ndarray:
        """image (H, W, 3) uint8 RGB, instruction (S, S, 3) uint8 RGB -> (H, W) float32 in [0, 1]."""
        return self.predict_batch([image], [instruction])[0]

    def predict_batch(self, images: Sequence[np.ndarray] | np.ndarray,
                      instructions: Sequence[np.ndarray] | np.ndarray) -> np.ndarray:
        """B images (H, W, 3) uint8 of one size and B instructions -> (B, H, W) float32 in [0, 1]."""
        if len(images) != len(instructions) or len(images) == 0:
            raise InputError(f"predict_batch: need as many images as instructions (>= 1), got "
                             f"{len(images)} and {len(instructions)}")
        for k, (im, ins) in enumerate(zip(images, instructions)):
            check_rgb(im, f"image {k}")
            check_rgb(ins, f"instruction {k}")
        hw = images[0].shape[:2]
        if any(im.shape[:2] != hw for im in images):
            raise InputError("predict_batch: all images must have the same size")
        x = np.stack([network_input(resize_rgb(im, self.input_hw), resize_rgb(ins, self.input_hw))
                      for im, ins in zip(images, instructions)])
        out = self.forward(x)
        prob = (out[:, 0] + 1.0) * 0.5
        return np.stack([self._to_image_size(p, hw) for p in prob])

    def forward(self, x: np.ndarray) -> np.ndarray:
        """Raw generator: (B, 6, h, w) float32 in [-1, 1] -> (B, 1, h, w) float32 in [-1, 1]."""
        with self._lock, torch.inference_mode():
            return self.generator(torch.from_numpy(np.ascontiguousarray(x, np.float32))).numpy()

    @staticmethod
    def _to_image_size(prob: np.ndarray, hw: tuple[int, int]) -> np.ndarray:
        if prob.shape != tuple(hw):
            prob = cv2.resize(prob, (hw[1], hw[0]), interpolation=cv2.INTER_LINEAR)
        return np.clip(prob, 0.0, 1.0).astype(np.float32)
