"""The one configuration of a closed-loop run, validated on construction."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal, get_args

from navviz.errors import NavvizError
from navviz.route.instruction import STYLES
from navviz.sim.config import LAYOUTS

Localization = Literal["gps", "pose"]
# what the instruction is turned to: the vehicle's heading as its low-cost compass measures it,
# or the drawn route's heading at the progress estimate
HeadingSource = Literal["compass", "route"]
HEADING_SOURCES: tuple[str, ...] = get_args(HeadingSource)
# the planners that are not a shipped model: the route placed by the pose estimate, the
# true lane path at the precise pose (upper bound), and no path at all (lower bound)
BASELINES: tuple[str, ...] = ("geometric", "oracle", "blank")


class DriveError(NavvizError):
    """A closed-loop run cannot start or had to stop (the message says which and why)."""


@dataclass(frozen=True)
class DriveConfig:
    """Everything that decides a closed-loop run; the same config gives the same run."""

    world_seed: int = 0  # the campus
    layout: str = "grid-v1"  # navviz.sim.layout: grid-v1 (what the shipped weights know) or proc-v1
    route: str = "test"  # a named route of navviz.sim.routes, or nodes "i,j;i,j;..." of the road grid
    # a shipped network or ensemble (or a checkpoint in ``weights``), or one of BASELINES; the
    # default is the ensemble navviz.model.ENSEMBLES says was chosen on validation
    model: str = "rand_navi_ens"
    weights: str | None = None  # a folder of <model>.safetensors instead of the shipped weights
    style: str = "ahead"  # instruction style the model knows: ahead (the shipped weights) or whole (navviz.route)
    localization: Localization = "gps"  # where the instruction is centred: the GPS estimate, or the precise pose
    gps_bias_m: float = 2.5  # drifting GPS bias, stationary standard deviation per axis, metres
    gps_noise_m: float = 0.5  # GPS white noise per axis, metres
    gps_rate_hz: float = 2.0  # low-cost GPS fix rate
    gps_tau_s: float = 120.0  # time constant of the bias drift
    # The ``ahead`` instruction is turned to this heading (the ``whole`` style keeps the GPS
    # track's). "route" (the reports before 2026-12-24's third session): the drawn route's
    # heading at the progress estimate; a few metres of error along the road, or a corner of
    # the hand-drawn route, turns the whole crop by up to the turn's angle near a junction.
    # "compass": the vehicle's heading from a low-cost compass / IMU, with the drifting bias
    # and noise below. Validation worlds 2000-2002, shipped rand_navi: 28 of 30 runs completed
    # with this compass, 29 with a perfect heading, 24 with "route"
    heading: HeadingSource = "compass"
    compass_bias_deg: float = 3.0  # drifting compass bias, stationary standard deviation (time constant gps_tau_s)
    compass_noise_deg: float = 1.0  # compass white noise per control step
    seed: int = 0  # traffic, appearance, GPS noise, route drawing
    max_s: float = 600.0  # stop after this many simulated seconds (the result is marked partial)
    rate_hz: float = 10.0  # simulator, sensor and control rate
    image_hw: tuple[int, int] = (314, 648)  # camera image (height, width)
    laser_azimuth_steps: int = 1800  # laser columns per turn
    start_m: float = 15.0  # where on the route's lane path the vehicle starts
    end_margin_m: float = 25.0  # the route is completed this far before its lane path ends
    cruise_mps: float = 8.0  # the controller's top speed
    # the planner's prior for cost-map cells nobody has seen (the cost map's p_unknown, 0.5 in
    # the frame-by-frame evaluation). At 0.5 an unseen cell costs 0.69 against up to 6.9 for a
    # seen cell off the path, and the planner cut sharp turns through their unseen inside, off
    # the road (validation worlds 2000-2002, 30 runs: 21 completed at 0.5, 24 at 0.2 and at 0.05)
    unseen_p: float = 0.2
    # the planner's cost of each metre it does not drive after stopping before an obstacle
    # (PlannerConfig.stop_cost_per_m, 5 in the web tool): at 5 a stop before any obstacle in reach
    # beat driving on ground of path probability below e^-1 = 0.37, and the car stood behind a
    # parked car it had touched, or before a junction where the path faded. At 10 (e^-2 = 0.14),
    # validation worlds 2000-2002, 20 routes x 3 biases x 2 seeds: 113 of 120 runs completed
    # against 110, and 3 runs touched a vehicle against 7 (reports/validation/closed_loop_val_notes.md)
    stop_cost_per_m: float = 10.0
    route_error_m: float = 2.0  # RMS lateral error of the hand-drawn route
    cars: int = 8  # moving traffic, as in the simulator
    cyclists: int = 3
    pedestrians: int = 20
    crossers: int = 6
    lost_m: float = 6.0  # an intervention resets the vehicle to the route when it is farther off than this
    stuck_s: float = 15.0  # ... or slower than 0.3 m/s for this long
    off_road_reset_s: float = 3.0  # ... or off the road this long
    interventions: bool = True  # False: nobody takes over (the vehicle may leave the map)
    write_every: int = 1  # session frames: every k-th control step

    def __post_init__(self) -> None:
        if self.layout not in LAYOUTS:
            raise DriveError(f"layout: expected one of {', '.join(LAYOUTS)}, got {self.layout!r}")
        if self.style not in STYLES:
            raise DriveError(f"style: expected one of {', '.join(STYLES)}, got {self.style!r}")
        if self.localization not in ("gps", "pose"):
            raise DriveError(f"localization: expected gps or pose, got {self.localization!r}")
        if self.heading not in HEADING_SOURCES:
            raise DriveError(f"heading: expected one of {', '.join(HEADING_SOURCES)}, got {self.heading!r}")
        for name in ("max_s", "rate_hz", "gps_rate_hz", "gps_tau_s", "cruise_mps", "lost_m", "stuck_s",
                     "off_road_reset_s"):
            if not getattr(self, name) > 0:
                raise DriveError(f"{name}: must be positive, got {getattr(self, name)}")
        for name in ("gps_bias_m", "gps_noise_m", "compass_bias_deg", "compass_noise_deg", "route_error_m", "start_m",
                     "end_margin_m", "cars", "cyclists", "pedestrians", "crossers"):
            if getattr(self, name) < 0:
                raise DriveError(f"{name}: must not be negative, got {getattr(self, name)}")
        if not self.stop_cost_per_m >= 0.0:
            raise DriveError(f"stop_cost_per_m: must not be negative, got {self.stop_cost_per_m}")
        if not 0.0 <= self.unseen_p <= 1.0:
            raise DriveError(f"unseen_p: must be in [0, 1], got {self.unseen_p}")
        h, w = self.image_hw
        if h < 16 or w < 32:
            raise DriveError(f"image_hw: at least 16 x 32 pixels, got {self.image_hw}")
        if self.laser_azimuth_steps < 90 or self.write_every < 1:
            raise DriveError("laser_azimuth_steps must be >= 90 and write_every >= 1")

    @property
    def dt_s(self) -> float:
        return 1.0 / self.rate_hz

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> DriveConfig:
        unknown = set(d) - set(cls.__dataclass_fields__)
        if unknown:
            raise DriveError(f"drive config: unknown keys {sorted(unknown)}")
        d = dict(d)
        d.setdefault("unseen_p", 0.5)  # runs recorded before the field existed used the evaluation's prior
        d.setdefault("stop_cost_per_m", 5.0)  # ... and the planner's default stop cost
        if "heading" not in d:  # ... and turned the instruction to the route's heading, with no compass
            d.update(heading="route", compass_bias_deg=0.0, compass_noise_deg=0.0)
        if "image_hw" in d:
            d["image_hw"] = tuple(d["image_hw"])
        return cls(**d)
