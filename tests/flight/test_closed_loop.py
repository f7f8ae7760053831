"""The closed loop's bounds (flight/closed_loop.py): a CPU budget per flight, the controller rate against the
plant's, and a path of 20 m zigzag legs flown to its end by both NMPC solvers (docs/flight.md#closed-loop)."""

from __future__ import annotations

import numpy as np
import pytest

from aircraft.point_mass import PointMassPlant
from aircraft.types import Termination
from flight.closed_loop import MIN_CONTROLLER_RATE_HZ, cpu_budget_s, fly, initial_condition
from flight.l1 import L1Controller
from flight.nmpc_factory import make_nmpc
from flight.paths import straight_line
from flight.reference import reference_from_samples
from tests.helpers.tracking import ENVELOPE, LAGS, fly_point_mass


def _zigzag(legs: int, leg_m: float = 20.0) -> np.ndarray:
    half = leg_m / np.sqrt(2.0)
    x = half * np.arange(legs + 1)
    y = half * (np.arange(legs + 1) % 2)
    return np.column_stack([x, y, np.full(legs + 1, 500.0)])


def test_a_flight_past_its_cpu_budget_ends_with_its_log():
    reference = reference_from_samples(straight_line(2000.0))
    log = fly(PointMassPlant(LAGS), L1Controller(ENVELOPE), reference, initial=initial_condition(reference, 50.0),
              seed=0, controller_rate_hz=10.0, goal_radius_m=20.0, max_time_s=100.0, cpu_budget=0.0)
    assert log.termination is Termination.CPU_BUDGET
    assert len(log.columns["t_s"]) >= 1 and log.duration_s < 1.0


def test_the_cpu_budget_grows_with_the_simulated_time():
    assert cpu_budget_s(600.0) > cpu_budget_s(60.0) >= 30.0


@pytest.mark.parametrize("rate_hz", [1e-300, 0.5 * MIN_CONTROLLER_RATE_HZ, 1000.0, float("nan")])
def test_a_controller_rate_outside_the_plants_is_refused(rate_hz):
    reference = reference_from_samples(straight_line(500.0))
    with pytest.raises(ValueError, match="controller rate must be"):
        fly(PointMassPlant(LAGS), L1Controller(ENVELOPE), reference, initial=initial_condition(reference, 50.0),
            seed=0, controller_rate_hz=rate_hz, goal_radius_m=20.0, max_time_s=60.0)


@pytest.mark.parametrize("options", [
    {"compile": False},
    pytest.param({"solver": "sqpmethod", "horizon_steps": 30, "dt_s": 0.2, "rk4_substeps": 1}, marks=pytest.mark.slow)])
def test_a_zigzag_of_20_m_legs_is_flown_to_an_end_within_bounded_solves(options):
    controller = make_nmpc(ENVELOPE, LAGS, options)
    log = fly_point_mass(_zigzag(12), controller, max_time_s=30.0, rate_hz=5.0)
    assert log.termination in (Termination.GOAL_REACHED, Termination.TIMEOUT)
    assert log.cpu_time_s < cpu_budget_s(30.0)
    solves = log.controller_steps["solve_time_s"]
    assert np.all(solves < controller.options.max_solve_time_s + 2.0)  # one bounded solve never runs on
