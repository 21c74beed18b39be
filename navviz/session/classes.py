"""Semantic class ids of the simulator's truth images (``truth/classes/*.png``)."""

from __future__ import annotations

import numpy as np

UNKNOWN, ROAD, LANE_MARKING, SIDEWALK, CURB, GRASS = 0, 1, 2, 3, 4, 5
BUILDING, TREE, POLE, PARKED_CAR, MOVING_CAR, PEDESTRIAN, CYCLIST, SKY = 6, 7, 8, 9, 10, 11, 12, 13

NAMES: dict[int, str] = {
    UNKNOWN: "unknown", ROAD: "road", LANE_MARKING: "lane_marking", SIDEWALK: "sidewalk",
    CURB: "curb", GRASS: "grass", BUILDING: "building", TREE: "tree", POLE: "pole",
    PARKED_CAR: "parked_car", MOVING_CAR: "moving_car", PEDESTRIAN: "pedestrian",
    CYCLIST: "cyclist", SKY: "sky",
}
DRIVABLE: tuple[int, ...] = (ROAD, LANE_MARKING)
OBSTACLES: tuple[int, ...] = (BUILDING, TREE, POLE, PARKED_CAR, MOVING_CAR, PEDESTRIAN, CYCLIST)


def drivable_mask(classes: np.ndarray) -> np.ndarray:
    """(H, W) bool: pixels of ``classes: (H, W) uint8`` a vehicle may drive on."""
    return np.isin(classes, DRIVABLE)
