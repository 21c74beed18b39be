"""Every lat/lon <-> metres conversion in navviz, through pyproj.

A session's world frame is ENU metres about ``georef.origin_lat_lon``. Here that plane is a
transverse Mercator on the WGS84 ellipsoid centred on the origin (scale 1 on its meridian,
so distances are true to < 0.1 mm per km within a few km), which is what a surveyor's
"local grid" is and what pyproj computes exactly. The sphere formula this replaces was
off by 1-2 m per km, the size of the GPS offsets navviz studies.

    frame = LocalFrame.from_origin(48.137, 11.575)
    xy_m = frame.to_enu(lat_lon)          # (N, 2) degrees -> (N, 2) metres east, north
    lat_lon = frame.to_lat_lon(xy_m)      # and back
    to_enu = frame.from_crs("EPSG:25832") # a map's CRS (anything pyproj reads) -> local metres
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pyproj

from navviz.errors import NavvizError

WGS84 = "EPSG:4326"


class GeodesyError(NavvizError):
    """A CRS or coordinate that pyproj cannot use."""


def local_crs(origin_lat: float, origin_lon: float) -> pyproj.CRS:
    """The local transverse Mercator CRS whose (0, 0) is the origin, axes east, north, metres."""
    return pyproj.CRS.from_proj4(
        f"+proj=tmerc +lat_0={origin_lat!r} +lon_0={origin_lon!r} +k=1 +x_0=0 +y_0=0 +ellps=WGS84 +units=m +no_defs"
    )


@lru_cache(maxsize=32)
def _transformers(origin_lat: float, origin_lon: float) -> tuple[pyproj.Transformer, pyproj.Transformer]:
    """(lat/lon -> local, local -> lat/lon) transformers; building one costs ~ms, so they are reused."""
    local = local_crs(origin_lat, origin_lon)
    fwd = pyproj.Transformer.from_crs(WGS84, local, always_xy=True)
    inv = pyproj.Transformer.from_crs(local, WGS84, always_xy=True)
    return fwd, inv


def _as_n2(a: np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    arr = arr.reshape(-1, 2) if arr.size else arr.reshape(0, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name}: expected (N, 2), got {np.shape(a)}")
    return arr


@dataclass(frozen=True)
class LocalFrame:
    """The ENU metre plane of one session, centred on ``origin_lat_lon`` (WGS84 degrees)."""

    origin_lat: float
    origin_lon: float

    def __post_init__(self) -> None:
        lat, lon = float(self.origin_lat), float(self.origin_lon)
        if not (np.isfinite(lat) and np.isfinite(lon) and -90 < lat < 90 and -180 <= lon <= 180):
            raise GeodesyError(f"origin {lat}, {lon}: not a WGS84 latitude, longitude in degrees")
        object.__setattr__(self, "origin_lat", lat)
        object.__setattr__(self, "origin_lon", lon)

    @classmethod
    def from_origin(cls, lat: float, lon: float) -> LocalFrame:
        """The local frame whose (0, 0) is ``lat, lon`` degrees."""
        return cls(lat, lon)

    @property
    def origin_lat_lon(self) -> tuple[float, float]:
        return (self.origin_lat, self.origin_lon)

    @property
    def crs(self) -> pyproj.CRS:
        return local_crs(self.origin_lat, self.origin_lon)

    def to_enu(self, lat_lon: np.ndarray) -> np.ndarray:
        """WGS84 degrees ``(N, 2)`` lat, lon -> ``(N, 2) float64`` metres east, north."""
        ll = _as_n2(lat_lon, "lat_lon")
        fwd, _ = _transformers(self.origin_lat, self.origin_lon)
        x, y = fwd.transform(ll[:, 1], ll[:, 0])
        return np.stack([np.asarray(x, np.float64), np.asarray(y, np.float64)], 1)

    def to_lat_lon(self, xy_m: np.ndarray) -> np.ndarray:
        """Local metres ``(N, 2)`` east, north -> ``(N, 2) float64`` WGS84 degrees lat, lon."""
        xy = _as_n2(xy_m, "xy_m")
        _, inv = _transformers(self.origin_lat, self.origin_lon)
        lon, lat = inv.transform(xy[:, 0], xy[:, 1])
        return np.stack([np.asarray(lat, np.float64), np.asarray(lon, np.float64)], 1)

    def from_crs(self, crs: str | pyproj.CRS) -> CrsToLocal:
        """A converter from coordinates in ``crs`` (e.g. a map's world file) to local metres."""
        try:
            src = pyproj.CRS.from_user_input(crs)
        except pyproj.exceptions.CRSError as exc:
            raise GeodesyError(f"CRS {crs!r}: pyproj cannot read it ({exc})") from None
        return CrsToLocal(pyproj.Transformer.from_crs(src, self.crs, always_xy=True))


@dataclass(frozen=True)
class CrsToLocal:
    """Coordinates of one CRS, in its axis order x/easting/lon first, to a session's local metres."""

    transformer: pyproj.Transformer

    def __call__(self, xy_crs: np.ndarray) -> np.ndarray:
        """``(N, 2)`` CRS coordinates (x or lon first) -> ``(N, 2) float64`` local metres."""
        xy = _as_n2(xy_crs, "xy_crs")
        x, y = self.transformer.transform(xy[:, 0], xy[:, 1])
        out = np.stack([np.asarray(x, np.float64), np.asarray(y, np.float64)], 1)
        if not np.all(np.isfinite(out)):
            raise GeodesyError("coordinates outside the area their CRS can project")
        return out


def enu_to_lat_lon(xy_m: np.ndarray, origin_lat_lon: tuple[float, float]) -> np.ndarray:
    """Shortcut: local metres ``(N, 2)`` about ``origin_lat_lon`` -> WGS84 degrees ``(N, 2)``."""
    return LocalFrame(*origin_lat_lon).to_lat_lon(xy_m)


def lat_lon_to_enu(lat_lon: np.ndarray, origin_lat_lon: tuple[float, float]) -> np.ndarray:
    """Shortcut: WGS84 degrees ``(N, 2)`` -> local metres ``(N, 2)`` about ``origin_lat_lon``."""
    return LocalFrame(*origin_lat_lon).to_enu(lat_lon)


def fit_origin(xy_m: np.ndarray, lat_lon: np.ndarray) -> tuple[float, float]:
    """The origin whose local frame puts ``lat_lon (N, 2)`` fixes onto ``xy_m (N, 2)`` poses.

    The poses' frame is taken as ENU (x east, y north) with an unknown origin; two Gauss-Newton
    passes of the mean offset are exact to well under a millimetre for a few km.
    """
    xy, ll = _as_n2(xy_m, "xy_m"), _as_n2(lat_lon, "lat_lon")
    if len(xy) != len(ll) or len(xy) == 0:
        raise ValueError("fit_origin: needs matching, non-empty pose and fix arrays")
    origin = LocalFrame(float(np.mean(ll[:, 0])), float(np.mean(ll[:, 1])))
    for _ in range(3):
        offset = np.mean(origin.to_enu(ll) - xy, axis=0)  # where pose (0, 0) sits in this frame
        lat0, lon0 = origin.to_lat_lon(offset[None])[0]
        origin = LocalFrame(lat0, lon0)
    return origin.origin_lat_lon
