"""The closed loop (flight/closed_loop.py) in JSBSim: airframes flown by the NMPC and the L1 law along a curved,
climbing path well inside their envelopes."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from aircraft.airframe import load_airframe
from aircraft.jsbsim_plant import JSBSimPlant
from aircraft.point_mass import lags_of
from aircraft.types import Termination
from flight.closed_loop import fly, initial_condition
from flight.l1 import L1Controller
from flight.log import tracking_summary
from flight.nmpc import NMPCController
from flight.paths import s_curve_climb
from flight.reference import reference_from_samples
from planners.terrain import GaussianPeaksTerrain

pytestmark = [pytest.mark.jsbsim, pytest.mark.slow]

FLAT = GaussianPeaksTerrain((8000.0, 8000.0), np.array([[4000.0, 4000.0, 0.0, 500.0, 500.0]]))


def _s_curve(envelope, start_z_m: float) -> np.ndarray:
    """An S: two turns of 60 deg at 1.25 x the minimum radius, climbing at half the max climb angle."""
    v = envelope.cruise_speed_mps
    return s_curve_climb(1.25 * envelope.min_turn_radius_m, turn_rad=np.pi / 3, climb_rad=0.5 * envelope.max_climb_rad,
                         lead_in_m=2.0 * v, ramp_m=4.0 * v, start_m=(500.0, 1000.0, start_z_m))


@cache  # the calm c172p NMPC flight serves two tests
def _fly(name: str, turbulence: str, controller_kind: str = "nmpc"):
    airframe = load_airframe(name)
    envelope = airframe.envelope
    reference = reference_from_samples(_s_curve(envelope, 600.0 if name == "c172p" else 200.0))
    if controller_kind == "nmpc":
        controller = NMPCController(envelope, lags_of(airframe))
    else:
        controller = L1Controller(envelope)
    plant = JSBSimPlant(airframe, FLAT, turbulence=turbulence)
    try:
        log = fly(plant, controller, reference, initial=initial_condition(reference, envelope.cruise_speed_mps),
                  seed=3, controller_rate_hz=10.0, goal_radius_m=30.0, max_time_s=200.0)
    finally:
        plant.close()
    return log, tracking_summary(log), envelope


@pytest.mark.parametrize("turbulence, limit_m", [("none", 5.0), ("moderate", 10.0)])
def test_c172p_nmpc_follows_a_curved_climbing_path(turbulence, limit_m):
    log, summary, envelope = _fly("c172p", turbulence)
    assert log.termination is Termination.GOAL_REACHED
    assert summary["cross_track_rms_m"] < limit_m
    assert summary["fallbacks"] == 0
    # Commands stay inside the envelope (the bank bound sits below the envelope's limit).
    assert np.max(np.abs(log.columns["cmd_bank_rad"])) <= envelope.max_bank_rad
    assert np.max(log.columns["cmd_flight_path_rad"]) <= envelope.max_climb_rad + 1e-9
    assert np.all(log.columns["cmd_airspeed_mps"] >= envelope.min_speed_mps - 1e-9)


@pytest.mark.parametrize("turbulence, limit_m", [("none", 5.0), ("moderate", 10.0)])
def test_uav_nmpc_follows_a_curved_climbing_path(turbulence, limit_m, airframe_or_skip):
    airframe_or_skip("aerosonde")  # the project's UAV airframe
    log, summary, envelope = _fly("aerosonde", turbulence)
    assert log.termination is Termination.GOAL_REACHED
    assert summary["cross_track_rms_m"] < limit_m
    assert np.max(np.abs(log.columns["cmd_bank_rad"])) <= envelope.max_bank_rad


def test_c172p_l1_follows_the_same_path_less_closely_than_the_nmpc():
    _, l1, _ = _fly("c172p", "none", "l1")
    _, nmpc, _ = _fly("c172p", "none", "nmpc")
    assert l1["termination"] == "goal_reached"
    assert l1["cross_track_rms_m"] < 10.0
    assert nmpc["cross_track_rms_m"] < l1["cross_track_rms_m"]
