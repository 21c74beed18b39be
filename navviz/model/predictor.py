"""Inference: (camera image, instruction) -> path probability at the image's resolution.

The generator runs in eval mode (BatchNorm with its running statistics) and, unless the
checkpoint's ``GeneratorConfig.dropout_at_inference`` says otherwise, with dropout off:
pix2pix keeps dropout on at test time ("we ran the generator net exactly as in
training"), which makes every call a different sample; the UI needs the same answer for the
same input, so navviz's default is deterministic. A lock serialises the forward, so one
``Predictor`` can be shared by UI callback threads.

For speed the forward runs on an inference copy of the generator made once at
construction: every BatchNorm (eval mode: a fixed per-channel affine map) is folded into the
convolution before it, and the weights are in channels-last layout (oneDNN's fast path for
the transposed convolutions). The result equals the plain eval forward up to float rounding
(~1e-6); the generator passed in is left as it was, apart from ``eval()``. Change its
weights afterwards and the predictor does not see it: build a new ``Predictor``.
"""

from __future__ import annotations

import copy
import threading
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from torch import nn

from navviz.model.checkpoint import CheckpointInfo, load_networks
from navviz.model.networks import UnetGenerator
from navviz.model.preprocess import InputError, check_rgb, network_input, resize_rgb, upsample_prob


def fold_batchnorm(generator: nn.Module) -> nn.Module:
    """An eval-only copy of ``generator`` with each ``Conv2d``/``ConvTranspose2d`` that is
    directly followed by a ``BatchNorm2d`` (in an ``nn.Sequential``) merged with it, the
    BatchNorm replaced by ``nn.Identity`` (the layer indices stay the same).

    Eval BatchNorm is y = (x - mean) * g + b with g = weight / sqrt(var + eps), per output
    channel, so conv-then-BN equals one conv with weights scaled by g and bias
    (bias - mean) * g + b. A Conv2d's output channels are weight dim 0, a
    ConvTranspose2d's dim 1."""
    net = copy.deepcopy(generator).eval()
    for seq in net.modules():
        if not isinstance(seq, nn.Sequential):
            continue
        names = list(seq._modules)
        for a, b in zip(names[:-1], names[1:]):
            conv, bn = seq._modules[a], seq._modules[b]
            if not (isinstance(conv, nn.Conv2d | nn.ConvTranspose2d) and isinstance(bn, nn.BatchNorm2d)):
                continue
            if conv.groups != 1 or not bn.track_running_stats:
                continue
            assert bn.running_var is not None and bn.running_mean is not None  # tracked running stats
            with torch.no_grad():
                g = bn.weight / torch.sqrt(bn.running_var + bn.eps)
                shape = (-1, 1, 1, 1) if isinstance(conv, nn.Conv2d) else (1, -1, 1, 1)
                bias = conv.bias if conv.bias is not None else torch.zeros_like(bn.running_mean)
                conv.weight = nn.Parameter(conv.weight * g.reshape(shape), requires_grad=False)
                conv.bias = nn.Parameter((bias - bn.running_mean) * g + bn.bias, requires_grad=False)
            seq._modules[b] = nn.Identity()
    for p in net.parameters():
        p.requires_grad_(False)
    return net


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
        # the inference copy (BatchNorm folded, channels-last); dropout keeps its mode
        # (torch's stubs of Module.to leave out memory_format, which it takes)
        self._net = fold_batchnorm(generator).to(memory_format=torch.channels_last)  # type: ignore[call-overload]
        for m in self._net.modules():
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
        resized: dict[int, np.ndarray] = {}  # one resize per distinct array (compare mode repeats the image)

        def small(a: np.ndarray) -> np.ndarray:
            if id(a) not in resized:
                resized[id(a)] = resize_rgb(a, self.input_hw)
            return resized[id(a)]

        x = np.stack([network_input(small(im), small(ins)) for im, ins in zip(images, instructions)])
        out = self.forward(x)
        prob = (out[:, 0] + 1.0) * 0.5
        return np.stack([upsample_prob(p, hw) for p in prob])

    def forward(self, x: np.ndarray) -> np.ndarray:
        """Raw generator: (B, 6, h, w) float32 in [-1, 1] -> (B, 1, h, w) float32 in [-1, 1]."""
        t = torch.from_numpy(np.ascontiguousarray(x, np.float32)).contiguous(memory_format=torch.channels_last)
        with self._lock, torch.inference_mode():
            return self._net(t).contiguous().numpy()


class MeanPredictor(Predictor):
    """The mean path probability of several networks of one input size (an ensemble): each
    member's raw output on the same input, averaged, then the ``Predictor``'s post-processing."""

    def __init__(self, members: Sequence[Predictor]) -> None:  # no generator of its own
        if not members:
            raise InputError("MeanPredictor: needs at least one member")
        sizes = {m.input_hw for m in members}
        if len(sizes) > 1:
            raise InputError(f"MeanPredictor: members of different input sizes {sorted(sizes)}")
        self.members = tuple(members)
        self.cfg = members[0].cfg
        self.info = None

    def forward(self, x: np.ndarray) -> np.ndarray:
        return np.stack([m.forward(x) for m in self.members]).mean(axis=0, dtype=np.float32)
