"""Airframe files (aircraft/airframe.py, aircraft/airframes/): every shipped file loads with a consistent envelope;
an unknown name lists the known ones."""

from __future__ import annotations

import math

import pytest

from aircraft.airframe import AIRFRAMES, UnknownAirframeError, load_airframe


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
