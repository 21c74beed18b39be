"""Weak path labels: the driven trajectory projected into the image (flat ground).

Also the flat-ground geometry (``footprint_mask``, ``project_laser``) that the cost map
and the evaluation's geometric baseline reuse.
"""

from navviz.labels.check import LabelCheck, check_labels
from navviz.labels.footprint import footprint_mask
from navviz.labels.geometric import geometric_path_mask, route_in_vehicle
from navviz.labels.projection import (
    ground_to_image_homography,
    pixel_ground_xy,
    project_laser,
    project_vehicle_points,
)
from navviz.labels.trajectory import arc_length, cut_polyline, future_trajectory_vehicle, resample_polyline
from navviz.labels.weak import LabelConfig, PathLabel, label_from_geometry, weak_label

__all__ = [
    "LabelCheck", "LabelConfig", "PathLabel", "arc_length", "check_labels", "cut_polyline", "footprint_mask", "future_trajectory_vehicle",
    "geometric_path_mask", "ground_to_image_homography", "label_from_geometry", "pixel_ground_xy",
    "project_laser", "project_vehicle_points", "resample_polyline", "route_in_vehicle", "weak_label",
]
