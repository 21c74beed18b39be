"""The one configuration of a simulated drive (world, route, sensors, GPS, drawing, traffic)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from navviz.errors import NavvizError

ROUTE_NAMES = ("demo", "train", "train_cw", "train_fig", "train_zig", "test", "tour")
LAYOUTS = ("grid-v1", "proc-v1")  # navviz.sim.layout: the legacy grid (default) and the procedural networks


class SimConfigError(NavvizError):
    """A simulator setting is out of range."""


@dataclass(frozen=True)
class SimConfig:
    """Everything that decides a simulated drive; the same config gives the same bytes."""

    world_seed: int = 0  # the campus: road layout (jitter in grid-v1, the whole network in proc-v1), objects
    route: str = "demo"  # demo (short, T-junction + crossroad), train (loop), test (longer, other turns), tour
    layout: str = "grid-v1"  # grid-v1: the legacy grid the shipped weights know; proc-v1: procedural networks
    decisions: int = 10  # junction decisions of the planned ``tour`` route
    drive_seed: int = 0  # traffic, appearance, driver wander, GPS noise, route drawing
    frames: int | None = None  # cap on the number of frames (None: the route's default length)
    rate_hz: float = 10.0  # camera, laser and pose rate
    image_hw: tuple[int, int] = (314, 648)  # camera image (height, width) pixels
    focal_px: float = 330.0  # fx = fy, pixels (for the default width; scaled with width)
    camera_forward_m: float = 1.2  # camera ahead of the rear axle
    camera_height_m: float = 1.45  # camera above the ground
    camera_pitch_deg: float = 5.0  # camera pitched down, degrees
    laser_rings: int = 16  # VLP-16: 16 rings over -15..+15 degrees
    laser_azimuth_steps: int = 1800  # columns per turn (16 x 1800 = 28,800 rays)
    laser_height_m: float = 1.9  # laser above the ground (0.3 m ahead of the rear axle)
    laser_max_range_m: float = 100.0  # no return beyond this
    laser_range_noise_m: float = 0.02  # range noise, standard deviation
    cruise_mps: float = 8.0  # the driver's speed on straight roads
    wander_sigma_m: float = 0.3  # lateral wander in the lane, standard deviation
    wander_length_m: float = 30.0  # correlation length of the wander along the road
    wander_max_m: float = 0.6  # the wander never exceeds this
    gps_rate_hz: float = 2.0  # low-cost GPS fix rate
    gps_bias_sigma_m: float = 2.5  # drifting bias per axis, standard deviation
    gps_bias_tau_s: float = 120.0  # time constant of the bias drift
    gps_noise_sigma_m: float = 0.5  # white noise per axis, standard deviation
    route_error_m: float = 2.0  # RMS lateral error of the drawn route
    route_spacing_m: tuple[float, float] = (5.0, 15.0)  # spacing range of drawn route points
    cars: int = 8  # moving cars (besides one slow car ahead of the ego on the demo/train/test start)
    cyclists: int = 3
    pedestrians: int = 20  # walking along the sidewalks
    crossers: int = 6  # pedestrians who cross the road mid-block when no vehicle is close
    shadows: bool = True  # random shadow patches on the ground
    jpeg_quality: int = 90
    truth_classes: bool = True  # write truth/classes/*.png per frame

    def __post_init__(self) -> None:
        if self.route not in ROUTE_NAMES:
            raise SimConfigError(f"route: expected one of {', '.join(ROUTE_NAMES)}, got {self.route!r}")
        if self.layout not in LAYOUTS:
            raise SimConfigError(f"layout: expected one of {', '.join(LAYOUTS)}, got {self.layout!r}")
        if self.decisions < 1:
            raise SimConfigError(f"decisions: need at least 1, got {self.decisions}")
        if self.frames is not None and self.frames < 2:
            raise SimConfigError(f"frames: need at least 2, got {self.frames}")
        h, w = self.image_hw
        if h < 8 or w < 8:
            raise SimConfigError(f"image_hw: too small {self.image_hw}")
        for name in ("rate_hz", "focal_px", "camera_height_m", "laser_max_range_m", "cruise_mps", "gps_rate_hz",
                     "gps_bias_tau_s", "wander_length_m"):
            if not getattr(self, name) > 0:
                raise SimConfigError(f"{name}: must be positive, got {getattr(self, name)}")
        for name in ("laser_range_noise_m", "wander_sigma_m", "wander_max_m", "gps_bias_sigma_m", "gps_noise_sigma_m",
                     "route_error_m", "cars", "cyclists", "pedestrians", "crossers"):
            if getattr(self, name) < 0:
                raise SimConfigError(f"{name}: must not be negative, got {getattr(self, name)}")
        lo, hi = self.route_spacing_m
        if not 0 < lo <= hi:
            raise SimConfigError(f"route_spacing_m: expected 0 < low <= high, got {self.route_spacing_m}")
        if self.laser_rings < 2 or self.laser_azimuth_steps < 8:
            raise SimConfigError("laser: need at least 2 rings and 8 azimuth steps")
        if not 1 <= self.jpeg_quality <= 100:
            raise SimConfigError(f"jpeg_quality: expected 1..100, got {self.jpeg_quality}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)
