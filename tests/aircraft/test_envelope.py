"""Shipped envelopes and time constants against fresh JSBSim measurements."""

from __future__ import annotations

import math

import pytest

from aircraft.airframe import AIRFRAMES, load_airframe
from aircraft.envelope_sweep import trim_throttle
from aircraft.identify import fit_rms, identify_time_constants

pytestmark = pytest.mark.jsbsim

# Each boundary must trim this far inside and fail this far outside. Outside is wider for angles
# because JSBSim's trim success is not monotonic just past the climb edge (c172p, see envelope_sweep).
ANGLE_INSIDE_RAD = math.radians(0.5)
ANGLE_OUTSIDE_RAD = math.radians(1.0)
# Stated accuracy of the point-mass lags: the shipped tau reproduces each JSBSim step response
# with an RMS error below this fraction of the step.
MAX_FIT_RMS = 0.15


def _speed_tolerance_mps(airframe):
    return max(0.5, 0.02 * airframe.margins.cruise_speed_mps)


@pytest.mark.parametrize("name", AIRFRAMES)
def test_shipped_envelope_is_bracketed_by_fresh_trims(name):
    """A coarse fresh measurement: each shipped boundary trims one tolerance inside and fails one outside."""
    airframe = load_airframe(name)
    m, h = airframe.measured, airframe.measured.altitude_m
    dv, da, do = _speed_tolerance_mps(airframe), ANGLE_INSIDE_RAD, ANGLE_OUTSIDE_RAD
    cruise = m.cruise_speed_mps

    def trims(speed, gamma):
        return math.isfinite(trim_throttle(airframe, speed, gamma, h))

    assert trims(m.stall_speed_mps + dv, 0.0) and not trims(m.stall_speed_mps - dv, 0.0)
    assert trims(m.max_speed_mps - dv, 0.0) and not trims(m.max_speed_mps + dv, 0.0)
    assert trims(cruise, m.max_climb_rad - da) and not trims(cruise, m.max_climb_rad + do)
    assert trims(cruise, -m.max_descent_rad + da) and not trims(cruise, -m.max_descent_rad - do)
    assert trim_throttle(airframe, cruise, 0.0, h) == pytest.approx(m.cruise_throttle, abs=0.01)


@pytest.mark.parametrize("name", AIRFRAMES)
def test_shipped_time_constants_reproduce_jsbsim_step_responses(name):
    airframe = load_airframe(name)
    shipped = airframe.time_constants
    identified = identify_time_constants(airframe)
    for response, tau_s in (
        (identified.roll, shipped.roll_s),
        (identified.flight_path, shipped.flight_path_s),
        (identified.airspeed, shipped.airspeed_s),
    ):
        error = fit_rms(response.t_s, response.response, response.initial, response.commanded, tau_s)
        assert error < MAX_FIT_RMS, response.quantity
        assert response.tau_s == pytest.approx(tau_s, rel=0.15), response.quantity
