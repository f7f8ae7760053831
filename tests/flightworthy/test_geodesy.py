"""flightworthy.geodesy: the WGS-84 radii of curvature that the terrain frames and JSBSim's tangent plane share."""

from __future__ import annotations

import math

import pytest

from aircraft.jsbsim_adapter import GeodeticReference
from flightworthy.geodesy import DEFAULT_LON_LAT_DEG, WGS84_A_M, WGS84_E2, radii_of_curvature_m
from planners.georef import default_reference, metres_per_degree


def test_radii_at_the_equator_and_the_pole():
    meridian_m, normal_m = radii_of_curvature_m(0.0)
    assert meridian_m == pytest.approx(WGS84_A_M * (1 - WGS84_E2)) and normal_m == WGS84_A_M
    meridian_pole_m, normal_pole_m = radii_of_curvature_m(90.0)
    assert meridian_pole_m == pytest.approx(normal_pole_m)  # the ellipsoid is round at the pole
    assert meridian_pole_m == pytest.approx(6_399_593.6, abs=0.1)  # a^2 / b


@pytest.mark.parametrize("lat_deg", [-60.0, 0.0, 33.2, 45.0])
def test_the_terrain_frame_and_jsbsim_use_the_same_radii(lat_deg):
    east_m_per_deg, north_m_per_deg = metres_per_degree(lat_deg)
    north_m_per_rad, east_m_per_rad = GeodeticReference(lat_deg, 0.0, 0.0).radii_m()
    assert north_m_per_deg == pytest.approx(north_m_per_rad * math.pi / 180.0, rel=1e-15)
    assert east_m_per_deg == pytest.approx(east_m_per_rad * math.pi / 180.0, rel=1e-15)


def test_the_default_point_is_jsbsims_and_the_terrains():
    reference = GeodeticReference()
    assert (reference.lon_deg, reference.lat_deg) == DEFAULT_LON_LAT_DEG
    assert default_reference().origin_lonlat() == DEFAULT_LON_LAT_DEG
