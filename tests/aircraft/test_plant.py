"""Aircraft without flying: unit conversions, airframe files, termination reasons (no JSBSim run)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aircraft.airframe import AIRFRAMES, UnknownAirframeError, load_airframe
from aircraft.jsbsim_adapter import GeodeticReference, enu_to_geodetic, geodetic_to_enu
from aircraft.plant import Wind, detect_termination
from aircraft.types import AircraftState, Termination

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


def test_wind_from_west_blows_east():
    east, north = Wind(10.0, math.radians(270.0)).east_north_mps
    assert east == pytest.approx(10.0) and north == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("name", AIRFRAMES)
def test_every_airframe_file_loads_with_a_consistent_envelope(name):
    airframe = load_airframe(name)
    env = airframe.envelope
    assert env.min_speed_mps > airframe.measured.stall_speed_mps
    assert env.min_speed_mps < env.cruise_speed_mps < env.max_speed_mps
    assert 0 < env.max_climb_rad < airframe.measured.max_climb_rad
    assert 0 < env.max_descent_rad < airframe.measured.max_descent_rad
    assert env.min_turn_radius_m > env.cruise_speed_mps**2 / (9.80665 * math.tan(env.max_bank_rad))
    assert airframe.limits.max_abs_bank_rad > env.max_bank_rad
    assert airframe.limits.stall_airspeed_mps < airframe.measured.stall_speed_mps


def test_bad_airframe_name_lists_the_known_ones():
    with pytest.raises(UnknownAirframeError) as info:
        load_airframe("c173")
    message = str(info.value)
    assert "c173" in message and "c172p" in message
    assert isinstance(info.value, ValueError)


def _state(**changes) -> AircraftState:
    values = dict(t_s=0.0, position_m=(100.0, 100.0, 500.0), velocity_mps=(50.0, 0.0, 0.0), roll_rad=0.0,
                  pitch_rad=0.0, yaw_rad=0.0, airspeed_mps=50.0, terrain_m=100.0)
    values.update(changes)
    return AircraftState(**values)


@pytest.mark.parametrize(
    "changes, expected",
    [
        ({}, None),
        ({"roll_rad": math.nan}, Termination.NAN),
        ({"position_m": (100.0, 100.0, 100.0)}, Termination.TERRAIN_STRIKE),
        ({"position_m": (100.0, 100.0, 99.0)}, Termination.TERRAIN_STRIKE),
        ({"position_m": (-1.0, 100.0, 500.0)}, Termination.LEFT_MAP),
        ({"position_m": (100.0, 1001.0, 500.0)}, Termination.LEFT_MAP),
        ({"airspeed_mps": 20.0}, Termination.STALL),
        ({"roll_rad": math.radians(-70.0)}, Termination.LOSS_OF_CONTROL),
        ({"pitch_rad": math.radians(40.0)}, Termination.LOSS_OF_CONTROL),
    ],
)
def test_detect_termination_reasons(changes, expected):
    limits = load_airframe("c172p").limits
    reason = detect_termination(_state(**changes), limits=limits, x_bounds_m=(0.0, 1000.0), y_bounds_m=(0.0, 1000.0))
    assert reason is expected


def test_detect_termination_uses_the_terrain_object_when_given():
    class Wall:
        def height(self, x_m, y_m):
            return 600.0

    limits = load_airframe("c172p").limits
    assert detect_termination(_state(), limits=limits) is None
    assert detect_termination(_state(), limits=limits, terrain=Wall()) is Termination.TERRAIN_STRIKE
