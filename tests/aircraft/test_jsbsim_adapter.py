"""Coordinates between the plant's local east-north-up frame and JSBSim's geodetic one (aircraft/jsbsim_adapter.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aircraft.jsbsim_adapter import GeodeticReference, enu_to_geodetic, geodetic_to_enu

REFERENCES = [GeodeticReference(), GeodeticReference(-33.9, 151.2, 120.0), GeodeticReference(64.1, -21.9, 0.0)]


@settings(max_examples=200, deadline=None)
@given(
    x=st.floats(-20_000, 20_000), y=st.floats(-20_000, 20_000), z=st.floats(-100, 5000),
    ref=st.sampled_from(REFERENCES),
)
def test_enu_geodetic_round_trip_within_1mm_over_20km(x, y, z, ref):
    back = geodetic_to_enu(*enu_to_geodetic(x, y, z, ref), ref)
    assert np.allclose(back, (x, y, z), atol=1e-3, rtol=0.0)


def test_enu_to_geodetic_moves_the_right_way_by_the_right_amount():
    ref = GeodeticReference(45.0, 7.0, 0.0)
    lat_n, lon_n, _ = enu_to_geodetic(0.0, 1000.0, 0.0, ref)
    lat_e, lon_e, _ = enu_to_geodetic(1000.0, 0.0, 0.0, ref)
    assert lat_n > ref.lat_deg and lon_n == pytest.approx(ref.lon_deg)
    assert lon_e > ref.lon_deg and lat_e == pytest.approx(ref.lat_deg)
    # WGS-84 at 45 deg: 1 deg of latitude is 111.13 km, 1 deg of longitude 78.85 km.
    assert 1000.0 / (lat_n - ref.lat_deg) == pytest.approx(111_132.0, rel=1e-3)
    assert 1000.0 / (lon_e - ref.lon_deg) == pytest.approx(78_847.0, rel=1e-3)
