"""Training samples (image, instruction, path mask) and the three training recipes (the paper's variants).

``SampleArrays`` holds the samples at the network input size as uint8 (built and cached
per session by ``navviz.model.cache``). ``PathDataset`` turns them into tensors and applies
the recipe's random horizontal offsets (the paper's "random cropping strategy"):

- ``basic``: no offset;
- ``rand_navi``: the instruction only is shifted by a random offset;
- ``rand_per``: the image (with its path mask) and the instruction are both shifted, each
  by its own random offset.

Offsets are uniform integers in [-r W, r W] pixels, r = ``max_offset_rate``. With
``along_offset_rate`` a > 0 (beyond the paper), the instruction of ``rand_navi`` and
``rand_per`` is also shifted vertically, along the route, by a uniform integer in [-a H, a H]:
a GPS error has a component along the road too, which shows the turn early or late. Like pix2pix
(which flips by default), every recipe also mirrors the whole sample left-right with
probability ``flip_prob``: a drive that only turns left then also teaches right turns.
The randomness
of sample i in epoch e comes from ``(seed, epoch, i)`` alone, so a run is reproducible
under any number of loader workers or DDP ranks.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch
from torch.utils.data import Dataset

from navviz.model.config import RECIPES, ModelConfigError
from navviz.model.preprocess import InputError, network_input, shift_horizontal, shift_vertical


@dataclass(frozen=True)
class SampleArrays:
    """Samples at the network input size (H, W).

    images: (N, H, W, 3) uint8 RGB; instructions: (N, H, W, 3) uint8 RGB;
    masks: (N, H, W) uint8, 1 = path, 0 = obstacle or unknown.
    """

    images: np.ndarray
    instructions: np.ndarray
    masks: np.ndarray

    def __post_init__(self) -> None:
        n, h, w = self.masks.shape if self.masks.ndim == 3 else (None, None, None)
        ok = (n is not None and self.images.shape == (n, h, w, 3) and self.instructions.shape == (n, h, w, 3)
              and self.images.dtype == np.uint8 and self.instructions.dtype == np.uint8
              and self.masks.dtype == np.uint8)
        if not ok:
            raise InputError(
                "SampleArrays: expected images and instructions (N, H, W, 3) uint8 and masks (N, H, W) uint8; got "
                f"{self.images.shape} {self.images.dtype}, {self.instructions.shape} {self.instructions.dtype}, "
                f"{self.masks.shape} {self.masks.dtype}")

    def __len__(self) -> int:
        return int(self.masks.shape[0])

    @property
    def input_hw(self) -> tuple[int, int]:
        return int(self.masks.shape[1]), int(self.masks.shape[2])

    @staticmethod
    def concat(parts: Sequence[SampleArrays]) -> SampleArrays:
        """Join the samples of several sessions (they must share one input size)."""
        if not parts:
            raise InputError("SampleArrays.concat: no samples given")
        if len({p.input_hw for p in parts}) != 1:
            raise InputError(f"SampleArrays.concat: sessions at different sizes {[p.input_hw for p in parts]}")
        if len(parts) == 1:
            return parts[0]
        return SampleArrays(np.concatenate([p.images for p in parts]),
                            np.concatenate([p.instructions for p in parts]),
                            np.concatenate([p.masks for p in parts]))


Augment = Callable[[np.random.Generator, int], tuple[int, int]]


def _offsets_basic(rng: np.random.Generator, max_px: int) -> tuple[int, int]:
    return 0, 0


def _offsets_rand_navi(rng: np.random.Generator, max_px: int) -> tuple[int, int]:
    return 0, int(rng.integers(-max_px, max_px + 1))


def _offsets_rand_per(rng: np.random.Generator, max_px: int) -> tuple[int, int]:
    return int(rng.integers(-max_px, max_px + 1)), int(rng.integers(-max_px, max_px + 1))


# recipe -> (rng, max offset px) -> (image+mask offset px, instruction offset px)
RECIPE_OFFSETS: dict[str, Augment] = {
    "basic": _offsets_basic,
    "rand_navi": _offsets_rand_navi,
    "rand_per": _offsets_rand_per,
}


@dataclass(frozen=True)
class Sample:
    """One training pair after the recipe's offsets, still uint8 (for tests and viewers)."""

    image: np.ndarray  # (H, W, 3) uint8
    instruction: np.ndarray  # (H, W, 3) uint8
    mask: np.ndarray  # (H, W) uint8 in {0, 1}
    image_offset_px: int
    instruction_offset_px: int
    flipped: bool  # image, instruction and mask mirrored left-right (before the offsets)
    instruction_along_px: int = 0  # the instruction's vertical shift (down +), along the route


class PathDataset(Dataset):
    """Tensors for training: x (6, H, W) float32 in [-1, 1], y (1, H, W) float32 in {-1, 1}."""

    def __init__(self, samples: SampleArrays, recipe: str = "basic", max_offset_rate: float = 0.15,
                 seed: int = 0, flip_prob: float = 0.0, along_offset_rate: float = 0.0) -> None:
        if recipe not in RECIPE_OFFSETS:
            raise ModelConfigError(f"unknown training recipe {recipe!r}; choose one of {RECIPES}")
        if not 0.0 <= max_offset_rate < 0.5:
            raise ModelConfigError(f"max_offset_rate must be in [0, 0.5), got {max_offset_rate}")
        if not 0.0 <= along_offset_rate < 0.5:
            raise ModelConfigError(f"along_offset_rate must be in [0, 0.5), got {along_offset_rate}")
        if not 0.0 <= flip_prob <= 1.0:
            raise ModelConfigError(f"flip_prob must be in [0, 1], got {flip_prob}")
        self.flip_prob = flip_prob
        self.samples = samples
        self.recipe = recipe
        self.max_offset_px = int(round(max_offset_rate * samples.input_hw[1]))
        # only recipes that move the instruction move it along the route too
        self.max_along_px = int(round(along_offset_rate * samples.input_hw[0])) if recipe != "basic" else 0
        self.seed = seed
        self.epoch = 0

    def set_epoch(self, epoch: int) -> None:
        """Draw new offsets for a new epoch."""
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return len(self.samples)

    def sample(self, i: int) -> Sample:
        """Sample ``i`` of the current epoch with its offsets applied."""
        rng = np.random.default_rng([self.seed, self.epoch, int(i)])
        d_img, d_ins = RECIPE_OFFSETS[self.recipe](rng, self.max_offset_px)
        flip = bool(rng.random() < self.flip_prob)
        # drawn last, and only when asked for: runs without it draw what they always drew
        d_along = int(rng.integers(-self.max_along_px, self.max_along_px + 1)) if self.max_along_px else 0
        s = self.samples
        image, mask, instruction = np.asarray(s.images[i]), np.asarray(s.masks[i]), np.asarray(s.instructions[i])
        if flip:
            image, mask, instruction = image[:, ::-1], mask[:, ::-1], instruction[:, ::-1]
        image = np.ascontiguousarray(shift_horizontal(image, d_img))
        mask = np.ascontiguousarray(shift_horizontal(mask, d_img, replicate=False))
        instruction = np.ascontiguousarray(shift_vertical(shift_horizontal(instruction, d_ins), d_along))
        return Sample(image, instruction, mask, d_img, d_ins, flip, d_along)

    def __getitem__(self, i: int) -> tuple[torch.Tensor, torch.Tensor]:
        s = self.sample(i)
        x = network_input(s.image, s.instruction)
        y = s.mask[None].astype(np.float32) * 2.0 - 1.0
        return torch.from_numpy(x), torch.from_numpy(y)


def turning_samples(samples: SampleArrays, min_shift_rate: float = 0.1) -> np.ndarray:
    """(N,) bool: samples whose path mask bends, i.e. whose centre column in the upper half
    of the path (rows 44-56 % of the height) lies more than ``min_shift_rate`` of the width
    away from the centre column at the bottom (the last 12 % of the rows)."""
    m = np.asarray(samples.masks).astype(bool)
    h, w = m.shape[1:]
    cols = np.arange(w, dtype=np.float64)

    def centre(rows: slice) -> np.ndarray:
        band = m[:, rows]
        return (band * cols).sum((1, 2)) / np.maximum(band.sum((1, 2)), 1)

    top, bottom = centre(slice(int(0.44 * h), int(0.56 * h))), centre(slice(int(0.88 * h), h))
    return np.abs(top - bottom) > min_shift_rate * w


def oversample_turns(samples: SampleArrays, factor: int) -> SampleArrays:
    """The samples with every turning sample repeated ``factor`` times in all.

    Most frames of a drive go straight, where the image alone predicts the path; repeating
    the frames that turn makes the instruction worth reading (measured: without it the
    shipped models' paths did not change with the instruction at junctions)."""
    if factor < 1:
        raise ModelConfigError(f"oversample factor must be >= 1, got {factor}")
    turn = np.nonzero(turning_samples(samples))[0]
    idx = np.concatenate([np.arange(len(samples))] + [turn] * (factor - 1))
    return SampleArrays(np.asarray(samples.images)[idx], np.asarray(samples.instructions)[idx],
                        np.asarray(samples.masks)[idx])


def ground_row_weight(calibration, input_hw: tuple[int, int], ref_m: float = 5.0,
                      max_weight: float = 6.0) -> tuple[float, ...]:
    """Per network-input row: the flat-ground distance of the row's centre pixel over
    ``ref_m``, clipped to [1, ``max_weight``] (rows at or above the horizon, where no path
can be: 1).

    A pixel's ground width grows with its distance, so a turn 12-15 m ahead is a sliver of
    a few rows; weighting the reconstruction loss by distance makes a metre of lateral
    error count about the same near and far (measured: see ``navviz.model.ship``)."""
    from navviz.labels.projection import pixel_ground_xy

    ground_xy, _, hit = pixel_ground_xy(calibration)
    h_img, w_img = hit.shape
    col = w_img // 2
    dist = np.hypot(ground_xy[:, col, 0], ground_xy[:, col, 1])
    w_full = np.where(hit[:, col], np.clip(dist / ref_m, 1.0, max_weight), 1.0)
    edges = np.linspace(0, h_img, input_hw[0] + 1).round().astype(int)
    return tuple(float(w_full[a:b].mean()) for a, b in zip(edges[:-1], edges[1:]))
