"""The energy window of the flown climb check (pipeline/flyability/limits.py ``energy_window_s``, kinds.py
``Samples.energy_climb_rad``; docs/flyability.md, "The flight in the air mass"; the choice measured in
docs/performance.md, "The energy window"): a burst of energy gain a few seconds long is no sustained climb
at the airframe's window but is one at a much shorter window; a climb beyond the airframe's that lasts
longer than the window is flagged at it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aircraft.airframe import load_airframe
from pipeline.config.scenario import load_scenario
from pipeline.flyability.checker import FLOWN_TOLERANCE, check
from pipeline.flyability.limits import aircraft_limits, energy_window_s
from pipeline.flyability.trajectory import Trajectory
from pipeline.reporting import CheckRequest, make_check_report
from tests.helpers.trajectories import FlatMap as Flat

ALTITUDE_M = 1000.0
STEP_S = 0.05


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("uav_hills")  # the aerosonde


@pytest.fixture(scope="module")
def limits(scenario):
    return aircraft_limits(scenario)


def _burst(scenario, limits, *, share: float, seconds: float):
    """Level at the flight speed, then ``seconds`` climbing at constant airspeed with ``share`` times the excess
    power the airframe sustains at :data:`ALTITUDE_M` (half-second cosine ramps), then level again: a log."""
    speed = float(limits.at_altitudes("flight_speed_mps", np.array([ALTITUDE_M]))[0])
    limit = float(limits.at_altitudes("max_climb_rad", np.array([ALTITUDE_M]))[0])
    gamma = math.asin(min(share * math.sin(limit), 0.95))
    t = np.arange(0.0, 20.0 + seconds + 20.0, STEP_S)
    ramp = np.clip(np.minimum(t - 20.0, 20.0 + seconds - t) / 0.5, 0.0, 1.0)
    angle = gamma * 0.5 * (1.0 - np.cos(np.pi * ramp))
    velocity = speed * np.column_stack([np.cos(angle), np.zeros_like(t), np.sin(angle)])
    position = np.vstack([np.zeros(3), np.cumsum(velocity[:-1], axis=0) * STEP_S]) + [100.0, 100.0, ALTITUDE_M]
    return Trajectory(t, position, velocity, airspeed_mps=np.full(len(t), speed))


def _climb_flagged(log, limits, window_s: float) -> bool:
    result = check(log, limits, Flat(), source="flown", tolerance=FLOWN_TOLERANCE, energy_window_s=window_s)
    return any(v.kind == "climb" and v.sustained for v in result.violations)


def test_a_short_burst_of_energy_is_no_sustained_climb_at_the_airframes_window(scenario, limits):
    tau_s = load_airframe(scenario.aircraft.name).time_constants.airspeed_s
    window_s = energy_window_s(scenario)
    assert window_s > 3.0 * tau_s  # the chosen window: several of the speed loop's time constants
    log = _burst(scenario, limits, share=2.0, seconds=3.0)  # twice the airframe's climb for 3 s
    assert not _climb_flagged(log, limits, window_s)
    assert _climb_flagged(log, limits, tau_s)  # one time constant reads it as the climb it was


def test_a_climb_beyond_the_airframe_that_outlasts_the_window_is_flagged_at_it(scenario, limits):
    window_s = energy_window_s(scenario)
    log = _burst(scenario, limits, share=1.3, seconds=2.0 * window_s)
    assert _climb_flagged(log, limits, window_s)
    within = _burst(scenario, limits, share=0.95, seconds=2.0 * window_s)
    assert not _climb_flagged(within, limits, window_s)


def test_a_report_reads_the_flown_climb_over_the_airframes_window(scenario, limits):
    log = _burst(scenario, limits, share=2.0, seconds=3.0)
    made = make_check_report(CheckRequest(terrain=Flat(), limits=limits, flown=log, scenario=scenario,
                                          termination="goal_reached", figures=False))
    assert made.report["air"]["energy_window_s"] == pytest.approx(energy_window_s(scenario))
    assert not [v for v in made.flown.violations if v.kind == "climb" and v.sustained]
