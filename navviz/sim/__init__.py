"""The procedural campus world and drive simulator (writes sessions via ``SessionWriter``)."""

from navviz.sim.config import ROUTE_NAMES, SimConfig, SimConfigError
from navviz.sim.simulate import Drive, drive, junction_truth, simulate

__all__ = ["ROUTE_NAMES", "Drive", "SimConfig", "SimConfigError", "drive", "junction_truth", "simulate"]
