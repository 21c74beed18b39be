"""Geodesy: local metres <-> WGS84 through pyproj, checked against pyproj's geodesic (an independent oracle)."""

from __future__ import annotations

import numpy as np
import pyproj
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from navviz.maps.geodesy import GeodesyError, LocalFrame, fit_origin
from navviz.sim.gps import enu_to_lat_lon, lat_lon_to_enu

GEOD = pyproj.Geod(ellps="WGS84")
lat_st, lon_st = st.floats(-70, 70), st.floats(-179, 179)
xy_st = st.floats(-3000, 3000)


@settings(max_examples=60, deadline=None)
@given(lat_st, lon_st, xy_st, xy_st)
def test_round_trip_to_the_millimetre(lat0, lon0, x, y):
    frame = LocalFrame.from_origin(lat0, lon0)
    xy = np.array([[x, y]])
    back = frame.to_enu(frame.to_lat_lon(xy))
    assert np.abs(back - xy).max() < 1e-3


@settings(max_examples=60, deadline=None)
@given(lat_st, lon_st, st.floats(0, 360), st.floats(1, 3000))
def test_metres_agree_with_the_geodesic(lat0, lon0, azimuth_deg, dist_m):
    """A point at a geodesic distance and azimuth from the origin (pyproj.Geod.fwd, a
    different algorithm from the projection) lands at that distance and bearing in metres."""
    lon1, lat1, _ = GEOD.fwd(lon0, lat0, azimuth_deg, dist_m)
    xy = LocalFrame.from_origin(lat0, lon0).to_enu(np.array([[lat1, lon1]]))[0]
    # on the origin's meridian the grid is true to scale and north; measured < 0.2 mm at 3 km
    expected = dist_m * np.array([np.sin(np.radians(azimuth_deg)), np.cos(np.radians(azimuth_deg))])
    assert np.linalg.norm(xy - expected) < 1e-3


def test_sim_gps_uses_the_ellipsoid_not_a_sphere():
    """1 km north at 48 deg: the old sphere of radius 6378137 m put it 1.16 m short of the true point."""
    lon1, lat1, _ = GEOD.fwd(11.0, 48.0, 0.0, 1000.0)
    ll = enu_to_lat_lon(np.array([[0.0, 1000.0]]), (48.0, 11.0))[0]
    _, _, err_m = GEOD.inv(ll[1], ll[0], lon1, lat1)
    assert err_m < 1e-3
    assert np.allclose(lat_lon_to_enu(ll[None], (48.0, 11.0)), [[0.0, 1000.0]], atol=1e-6)


def test_fit_origin_recovers_the_origin():
    lat0, lon0 = 49.0111, 8.4167
    rng = np.random.default_rng(3)
    xy = rng.uniform(-800, 800, (200, 2))
    ll = LocalFrame.from_origin(lat0, lon0).to_lat_lon(xy)
    lat, lon = fit_origin(xy, ll)
    _, _, err_m = GEOD.inv(lon, lat, lon0, lat0)
    assert err_m < 1e-3


def test_bad_origin_and_crs_are_named():
    with pytest.raises(GeodesyError, match="origin"):
        LocalFrame.from_origin(95.0, 0.0)
    with pytest.raises(GeodesyError, match="EPSG:999999"):
        LocalFrame.from_origin(48.0, 11.0).from_crs("EPSG:999999")


def test_from_crs_places_utm_coordinates():
    """A UTM easting/northing (EPSG:32632) lands where its lat/lon does in the local frame."""
    frame = LocalFrame.from_origin(48.137, 11.575)
    to_utm = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32632", always_xy=True)
    ll = np.array([[48.14, 11.58], [48.13, 11.56]])
    e, n = to_utm.transform(ll[:, 1], ll[:, 0])
    got = frame.from_crs("EPSG:32632")(np.stack([e, n], 1))
    assert np.abs(got - frame.to_enu(ll)).max() < 1e-3
