"""Trivial baselines, as predictors with the ``Predictor`` interface (``predict`` /
``predict_batch`` of (image, instruction) -> (H, W) float32 path probability), so every
caller scores them as one predictor among others, with one meaning everywhere:

- ``all_path``: every pixel is path (what a map that says nothing scores);
- ``blank_instruction``: the default model given an empty instruction (a uniform grey
  image, the colour outside the map): what the model does without being told the route;
- ``lane_keep``: the road the vehicle stands on, from the map's road mask in the
  instruction crop (road = the map's white, the route line and vehicle mark closed over),
  projected into the image on the flat ground: the road ahead, no route. It uses the crop
  only, so it sees the same localization error as the models.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from navviz.labels import pixel_ground_xy
from navviz.route.instruction import InstructionConfig
from navviz.session import Calibration

TRIVIAL = ("all_path", "blank_instruction", "lane_keep")  # = navviz.model.TRIVIAL_BASELINES
DEFAULT_INSTRUCTION = InstructionConfig()
ROAD_MIN_RGB = 246  # a crop pixel is road when every channel is at least this (the web map's white roads)


class AllPath:
    """Every pixel path, whatever it is told."""

    input_hw = None  # no network: no resolution ceiling of its own

    def predict(self, image: np.ndarray, instruction: np.ndarray) -> np.ndarray:
        return np.ones(image.shape[:2], np.float32)

    def predict_batch(self, images: Sequence[np.ndarray], instructions: Sequence[np.ndarray]) -> np.ndarray:
        return np.stack([self.predict(im, ins) for im, ins in zip(images, instructions)])


class BlankInstruction:
    """``predictor`` given a blank instruction (``blank_rgb`` everywhere) instead of the real one."""

    def __init__(self, predictor, blank_rgb: tuple[int, int, int] = (200, 200, 200)) -> None:
        self.predictor, self.blank_rgb = predictor, blank_rgb

    @property
    def input_hw(self) -> tuple[int, int]:
        return self.predictor.input_hw

    def _blank(self, instruction: np.ndarray) -> np.ndarray:
        return np.broadcast_to(np.asarray(self.blank_rgb, np.uint8), instruction.shape)

    def predict(self, image: np.ndarray, instruction: np.ndarray) -> np.ndarray:
        return self.predictor.predict(image, np.ascontiguousarray(self._blank(instruction)))

    def predict_batch(self, images: Sequence[np.ndarray], instructions: Sequence[np.ndarray]) -> np.ndarray:
        blank = np.ascontiguousarray(self._blank(instructions[0]))
        return self.predictor.predict_batch(list(images), [blank] * len(images))  # one array: resized once


class LaneKeep:
    """The road under the vehicle in the instruction's map crop, seen by one camera."""

    input_hw = None

    def __init__(self, calibration: Calibration, config: InstructionConfig = DEFAULT_INSTRUCTION,
                 max_distance_m: float = 30.0) -> None:
        self.config = config
        xy, _, hit = pixel_ground_xy(calibration)
        k = config.px_per_m
        cx, cy = (config.size_px - 1) / 2.0, config.vehicle_row_frac * (config.size_px - 1)
        col = np.round(cx - k * xy[..., 1]).astype(np.int64)  # left of the vehicle is left in the crop
        row = np.round(cy - k * xy[..., 0]).astype(np.int64)  # ahead is up
        s = config.size_px
        self.valid = hit & (xy[..., 0] > 0) & (xy[..., 0] <= max_distance_m) & (col >= 0) & (col < s) & (row >= 0) & (row < s)
        self.col, self.row = np.where(self.valid, col, 0), np.where(self.valid, row, 0)
        self.vehicle_px = (int(round(cx)), int(round(cy)))

    def road_under_vehicle(self, instruction: np.ndarray) -> np.ndarray:
        """(S, S) bool: the connected road region of the crop that holds the vehicle mark."""
        road = (instruction.min(axis=2) >= ROAD_MIN_RGB).astype(np.uint8)
        size = 2 * (self.config.route_width_px + self.config.vehicle_radius_px) + 3
        road = cv2.morphologyEx(road, cv2.MORPH_CLOSE, np.ones((size, size), np.uint8))
        n, labels = cv2.connectedComponents(road, connectivity=4)
        c, r = self.vehicle_px
        lab = labels[r, c]
        if lab == 0:  # the mark is off the road (a large offset): take the nearest road pixel
            ys, xs = np.nonzero(labels)
            if len(ys) == 0:
                return np.zeros(road.shape, bool)
            k = int(np.argmin((ys - r) ** 2 + (xs - c) ** 2))
            lab = labels[ys[k], xs[k]]
        return labels == lab

    def predict(self, image: np.ndarray, instruction: np.ndarray) -> np.ndarray:
        h, w = image.shape[:2]
        if (h, w) != self.valid.shape:
            raise ValueError(f"lane_keep: built for {self.valid.shape} images, got {(h, w)}")
        region = self.road_under_vehicle(instruction)
        return (self.valid & region[self.row, self.col]).astype(np.float32)

    def predict_batch(self, images: Sequence[np.ndarray], instructions: Sequence[np.ndarray]) -> np.ndarray:
        return np.stack([self.predict(im, ins) for im, ins in zip(images, instructions)])


def trivial_predictors(default_predictor, calibration: Calibration,
                       config: InstructionConfig = DEFAULT_INSTRUCTION) -> dict[str, object]:
    """The three trivial baselines for one camera, ``blank_instruction`` built on ``default_predictor``."""
    return {"all_path": AllPath(), "blank_instruction": BlankInstruction(default_predictor, config.outside_rgb),
            "lane_keep": LaneKeep(calibration, config)}


__all__ = ["TRIVIAL", "AllPath", "BlankInstruction", "LaneKeep", "trivial_predictors"]
