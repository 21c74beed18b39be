"""What every importer shares: the staged output folder, the low-cost GPS, map and route.

``staged_folder(out)`` yields a temporary folder beside ``out`` that replaces ``out`` in one
atomic rename (or exchange) only when the block succeeds; on any error or Ctrl-C it is removed,
so ``out`` is either a complete session or untouched. ``finish_import`` writes the non-frame streams through the
``SessionWriter`` with provenance kind ``import``.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from navviz import __version__, atomic
from navviz.io.errors import ImportInputError
from navviz.maps.geodesy import LocalFrame
from navviz.maps.placement import blank_map, place_world_file
from navviz.maps.routefile import drawn_route, read_route_file, resample_polyline, straight_runs
from navviz.session import Calibration, DrawnRoute, Georef, Provenance, SessionWriter
from navviz.sim.config import SimConfig
from navviz.sim.gps import simulate_gps

_SIM = SimConfig()
DEFAULT_GPS_SIGMA_M = float(np.hypot(_SIM.gps_bias_sigma_m, _SIM.gps_noise_sigma_m))


@contextmanager
def staged_folder(out: Path | str, overwrite: bool = False) -> Iterator[Path]:
    """A temporary folder beside ``out`` that replaces ``out`` when the block ends without error.

    The publication is ``navviz.atomic.staged_folder``'s: a new ``out`` is one rename, an
    existing one is swapped with the new folder in one ``renameat2(RENAME_EXCHANGE)`` (rename(2)
    cannot replace a non-empty folder), so a kill leaves the old session whole or the new one."""
    out = Path(out)
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise ImportInputError(out, "", "already exists and is not empty (pass --overwrite to replace it)")
    with atomic.staged_folder(out) as tmp:
        yield tmp


@dataclass(frozen=True)
class MapSpec:
    """``--map FILE.png --map-world FILE.pgw --map-crs CRS`` (all three, or none)."""

    image: Path
    world_file: Path
    crs: str


@dataclass(frozen=True)
class GpsNoise:
    """The low-cost GPS made from a precise one: total per-axis ``sigma_m``, split like the
    simulator's model into a drifting bias and white noise; ``seed`` makes it repeatable."""

    sigma_m: float = DEFAULT_GPS_SIGMA_M
    seed: int = 0
    rate_hz: float = _SIM.gps_rate_hz

    def fixes(self, stamp_s: np.ndarray, truth_xy_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(G,)`` stamps and ``(G, 2)`` ENU fixes of a track ``truth_xy_m (N, 2)`` at ``stamp_s (N,)``."""
        k = self.sigma_m / DEFAULT_GPS_SIGMA_M
        g = simulate_gps(stamp_s, truth_xy_m, self.rate_hz, k * _SIM.gps_bias_sigma_m, _SIM.gps_bias_tau_s,
                         k * _SIM.gps_noise_sigma_m, np.random.default_rng([self.seed, 17]))
        return g.stamp_s, g.enu_m

    def to_dict(self) -> dict[str, Any]:
        return {"sigma_m": self.sigma_m, "seed": self.seed, "rate_hz": self.rate_hz,
                "bias_tau_s": _SIM.gps_bias_tau_s, "model": "navviz.sim.gps (OU bias + white noise)"}


@dataclass
class ImportedStreams:
    """The non-frame streams of an import, in the session's local frame (ENU metres)."""

    frame: LocalFrame
    calibration: Calibration
    pose_stamp_s: np.ndarray  # (P,) float64
    poses_xyz_yaw: np.ndarray  # (P, 4) float64
    gps_stamp_s: np.ndarray  # (G,) float64
    gps_lat_lon: np.ndarray  # (G, 2) float64 degrees
    rates_hz: dict[str, float]
    params: dict[str, Any] = field(default_factory=dict)


def trajectory_route(xy_m: np.ndarray, georef: Georef, spacing_m: float = 5.0) -> DrawnRoute:
    """A placeholder route along the driven trajectory (until a drawn one is given)."""
    xy = resample_polyline(np.asarray(xy_m, np.float64), spacing_m)
    return DrawnRoute(georef.world_to_px(xy), straight_runs(xy))


def map_and_route(streams: ImportedStreams, map_spec: MapSpec | None,
                  route_file: Path | None) -> tuple[np.ndarray, Georef, DrawnRoute, dict[str, Any]]:
    """The map image, georef and route of an import, and what they came from (for the manifest)."""
    frame, xy = streams.frame, streams.poses_xyz_yaw[:, :2]
    route_ll = read_route_file(route_file).lat_lon if route_file else None
    if map_spec is not None:
        map_rgb, georef = place_world_file(map_spec.image, map_spec.world_file, map_spec.crs, frame)
        map_src = {"image": str(map_spec.image), "world_file": str(map_spec.world_file), "crs": map_spec.crs}
    else:
        extent = xy if route_ll is None else np.concatenate([xy, frame.to_enu(route_ll)])
        map_rgb, georef = blank_map(extent, frame)
        map_src = {"image": "blank"}
    route_src: dict[str, Any]
    if route_ll is not None:
        route, route_src = drawn_route(route_ll, frame, georef), {"file": str(route_file)}
    else:
        route, route_src = trajectory_route(xy, georef), {"file": None, "placeholder": "driven trajectory"}
    return map_rgb, georef, route, {"map": map_src, "route": route_src}


def finish_import(writer: SessionWriter, name: str, importer: str, source: Path, streams: ImportedStreams,
                  map_spec: MapSpec | None = None, route_file: Path | None = None) -> None:
    """Write poses, GPS, calibration, map and route, and the manifest (kind ``import``)."""
    map_rgb, georef, route, sources = map_and_route(streams, map_spec, route_file)
    params = {"source": str(source), "importer_version": __version__, **streams.params, **sources}
    writer.finish(
        name=name, provenance=Provenance("import", importer, params), calibration=streams.calibration,
        georef=georef, rates_hz=streams.rates_hz, pose_stamp_s=streams.pose_stamp_s,
        poses_xyz_yaw=streams.poses_xyz_yaw, gps_stamp_s=streams.gps_stamp_s, gps_lat_lon=streams.gps_lat_lon,
        gps_enu_m=streams.frame.to_enu(streams.gps_lat_lon), map_rgb=map_rgb, route=route,
    )
