"""The navigation cost map: path to the ground, laser obstacles, +/- Gaussian kernels;
the trajectory NLL of the paper's Table III; a lattice planner; mesh and ROS exports."""

from navviz.costmap.export import cost_map_mesh, render_cost_map, save_ros_map
from navviz.costmap.fusion import CostMap, CostMapBuilder, CostMapConfig, build_cost_map, trajectory_nll
from navviz.costmap.grid import GridConfig, top_view
from navviz.costmap.ground import GroundProjection, cast_obstacles, ground_projection, path_to_ground, visible_cells
from navviz.costmap.planner import (
    Lattice,
    PlannedPath,
    PlannerConfig,
    build_lattice,
    path_deviation,
    plan_path,
)

__all__ = [
    "CostMap", "CostMapBuilder", "CostMapConfig", "GridConfig", "GroundProjection", "Lattice", "PlannedPath", "PlannerConfig",
    "build_cost_map", "build_lattice", "cast_obstacles", "cost_map_mesh", "ground_projection", "path_deviation", "path_to_ground",
    "plan_path", "render_cost_map", "save_ros_map", "top_view", "trajectory_nll", "visible_cells",
]
