"""The session manifest: what a logged drive is, where it came from, how its sensors sit.

Parsed into frozen dataclasses with checks in ``__post_init__`` and ``to_dict`` /
``from_dict`` for the JSON on disk (``manifest.json``, see ``navviz.session.store``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

SCHEMA_VERSION = 1


class ManifestError(ValueError):
    """A manifest field is missing or malformed (the store adds the file name)."""


def _matrix(value: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ManifestError(f"{name}: not a numeric array ({exc})") from None
    if arr.shape != shape:
        raise ManifestError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ManifestError(f"{name}: contains NaN or infinite values")
    return arr


MAX_IMAGE_SIDE_PX = 16384  # camera image sides above this are refused (navviz.session.files)
MAX_COUNT = 10**10  # no stream of a drive has more records than this


def _int(value: Any, name: str, lo: int = 0, hi: int = MAX_COUNT) -> int:
    """A JSON integer in ``lo..hi`` (no bool, no float, no string)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ManifestError(f"{name}: expected an integer, got {value!r}")
    if not lo <= int(value) <= hi:
        raise ManifestError(f"{name}: {value} outside {lo}..{hi}")
    return int(value)


def _float(value: Any, name: str) -> float:
    """A finite JSON number."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ManifestError(f"{name}: expected a number, got {value!r}")
    if not np.isfinite(float(value)):
        raise ManifestError(f"{name}: not a finite number ({value})")
    return float(value)


def _str(value: Any, name: str) -> str:
    if not isinstance(value, str):
        raise ManifestError(f"{name}: expected a string, got {value!r}")
    return value


def _dict(value: Any, name: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ManifestError(f"{name}: expected an object, got {value!r}")
    return value


def _bool(value: Any, name: str) -> bool:
    if not isinstance(value, bool):
        raise ManifestError(f"{name}: expected true or false, got {value!r}")
    return value


def _pair(value: Any, name: str) -> list[Any]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ManifestError(f"{name}: expected a pair of numbers, got {value!r}")
    return list(value)


@dataclass(frozen=True)
class Calibration:
    """Camera and laser calibration.

    K: (3, 3) pinhole intrinsics in pixels; dist: (5,) OpenCV distortion (k1 k2 p1 p2 k3);
    image_hw: (height, width) in pixels; T_vehicle_camera / T_vehicle_laser: (4, 4) maps
    camera / laser points into the vehicle frame (x forward, y left, z up, origin on the
    ground under the rear axle).
    """

    K: np.ndarray
    dist: np.ndarray
    image_hw: tuple[int, int]
    T_vehicle_camera: np.ndarray
    T_vehicle_laser: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "K", _matrix(self.K, (3, 3), "calibration.K"))
        object.__setattr__(self, "dist", _matrix(self.dist, (5,), "calibration.dist"))
        for name in ("T_vehicle_camera", "T_vehicle_laser"):
            T = _matrix(getattr(self, name), (4, 4), f"calibration.{name}")
            if not np.allclose(T[3], [0, 0, 0, 1]) or not np.allclose(
                T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6
            ):
                raise ManifestError(f"calibration.{name}: not a rigid transform")
            object.__setattr__(self, name, T)
        K = self.K
        if not (K[0, 0] > 0 and K[1, 1] > 0 and np.allclose(K[2], [0, 0, 1]) and abs(np.linalg.det(K)) > 1e-9):
            raise ManifestError(f"calibration.K: not a pinhole intrinsic matrix (fx, fy > 0, last row 0 0 1), got {K.tolist()}")
        hw = tuple(_int(v, "calibration.image_hw", 1, MAX_IMAGE_SIDE_PX) for v in _pair(self.image_hw, "calibration.image_hw"))
        object.__setattr__(self, "image_hw", hw)

    def to_dict(self) -> dict[str, Any]:
        return {
            "K": self.K.tolist(),
            "dist": self.dist.tolist(),
            "image_hw": list(self.image_hw),
            "T_vehicle_camera": self.T_vehicle_camera.tolist(),
            "T_vehicle_laser": self.T_vehicle_laser.tolist(),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Calibration:
        return cls(**{k: d[k] for k in ("K", "dist", "image_hw", "T_vehicle_camera", "T_vehicle_laser")})


@dataclass(frozen=True)
class Georef:
    """Affine georeference of the plan-view map image.

    world_from_map_px: (2, 3) with [x, y]^T = A @ [u, v, 1]^T (world ENU metres from map
    pixels, u right, v down); origin_lat_lon: WGS84 degrees of world (0, 0), used to turn
    local ENU into latitude / longitude.
    """

    world_from_map_px: np.ndarray
    origin_lat_lon: tuple[float, float]

    def __post_init__(self) -> None:
        A = _matrix(self.world_from_map_px, (2, 3), "georef.world_from_map_px")
        if abs(np.linalg.det(A[:, :2])) < 1e-12:
            raise ManifestError("georef.world_from_map_px: singular")
        object.__setattr__(self, "world_from_map_px", A)
        lat, lon = (_float(v, "georef.origin_lat_lon") for v in _pair(self.origin_lat_lon, "georef.origin_lat_lon"))
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise ManifestError(f"georef.origin_lat_lon: out of range {self.origin_lat_lon}")
        object.__setattr__(self, "origin_lat_lon", (lat, lon))

    @property
    def metres_per_px(self) -> float:
        """Mean map scale in metres per pixel."""
        return float(np.sqrt(abs(np.linalg.det(self.world_from_map_px[:, :2]))))

    def px_to_world(self, uv: np.ndarray) -> np.ndarray:
        """Map pixels (N, 2) to world metres (N, 2)."""
        uv = np.asarray(uv, dtype=np.float64)
        return uv @ self.world_from_map_px[:, :2].T + self.world_from_map_px[:, 2]

    def world_to_px(self, xy: np.ndarray) -> np.ndarray:
        """World metres (N, 2) to map pixels (N, 2)."""
        A = self.world_from_map_px
        xy = np.asarray(xy, dtype=np.float64)
        return (xy - A[:, 2]) @ np.linalg.inv(A[:, :2]).T

    def to_dict(self) -> dict[str, Any]:
        return {
            "world_from_map_px": self.world_from_map_px.tolist(),
            "origin_lat_lon": list(self.origin_lat_lon),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Georef:
        return cls(d["world_from_map_px"], tuple(d["origin_lat_lon"]))


@dataclass(frozen=True)
class Provenance:
    """Where a drive came from: ``kind`` is "simulator" (generator + seeds) or "import"
    (importer + source); ``params`` holds the rest (seeds, route name, source path...)."""

    kind: str
    generator: str
    params: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in ("simulator", "import"):
            raise ManifestError(f"provenance.kind: expected 'simulator' or 'import', got {self.kind!r}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Provenance:
        d = _dict(d, "provenance")
        return cls(_str(d["kind"], "provenance.kind"), _str(d["generator"], "provenance.generator"),
                   dict(_dict(d.get("params", {}), "provenance.params")))


@dataclass(frozen=True)
class Counts:
    """How many records each stream holds; the store checks every file against these."""

    frames: int
    poses: int
    gps: int
    laser_points: int

    def __post_init__(self) -> None:
        for name in ("frames", "poses", "gps", "laser_points"):
            _int(getattr(self, name), f"counts.{name}")
        for name in ("frames", "poses", "gps"):
            if getattr(self, name) < 1:
                raise ManifestError(f"counts.{name}: a session needs at least one record of this stream, got 0")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Counts:
        return cls(*(_int(d[k], f"counts.{k}") for k in ("frames", "poses", "gps", "laser_points")))


@dataclass(frozen=True)
class Manifest:
    """The parsed ``manifest.json`` of a session."""

    name: str
    provenance: Provenance
    calibration: Calibration
    georef: Georef
    counts: Counts
    rates_hz: dict[str, float]
    has_truth: bool = False
    schema_version: int = SCHEMA_VERSION

    def __post_init__(self) -> None:
        if self.schema_version != SCHEMA_VERSION:
            raise ManifestError(
                f"schema_version: this navviz reads version {SCHEMA_VERSION}, the file says {self.schema_version}"
            )
        for key in ("camera", "laser", "gps", "pose"):
            rate = self.rates_hz.get(key)
            if rate is None or not _float(rate, f"rates_hz.{key}") > 0:
                raise ManifestError(f"rates_hz.{key}: missing or not positive")

    def to_dict(self) -> dict[str, Any]:
        return {
            "schema_version": self.schema_version,
            "name": self.name,
            "provenance": self.provenance.to_dict(),
            "calibration": self.calibration.to_dict(),
            "georef": self.georef.to_dict(),
            "counts": self.counts.to_dict(),
            "rates_hz": {k: float(v) for k, v in self.rates_hz.items()},
            "has_truth": self.has_truth,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Manifest:
        try:
            version = _int(d["schema_version"], "schema_version", 0, 10**6)
            if version != SCHEMA_VERSION:
                raise ManifestError(
                    f"schema_version: this navviz reads version {SCHEMA_VERSION}, the file says {version}"
                )
            return cls(
                name=_str(d["name"], "name"),
                provenance=Provenance.from_dict(d["provenance"]),
                calibration=Calibration.from_dict(_dict(d["calibration"], "calibration")),
                georef=Georef.from_dict(_dict(d["georef"], "georef")),
                counts=Counts.from_dict(_dict(d["counts"], "counts")),
                rates_hz=dict(_dict(d["rates_hz"], "rates_hz")),
                has_truth=_bool(d.get("has_truth", False), "has_truth"),
                schema_version=version,
            )
        except KeyError as exc:
            raise ManifestError(f"missing field {exc.args[0]!r}") from None
        except (TypeError, AttributeError, ValueError, OverflowError) as exc:
            if isinstance(exc, ManifestError):
                raise
            raise ManifestError(f"malformed field ({exc})") from None
