"""Flyability at altitude, end to end with the c172p's envelope table (JSBSim, NMPC, calm air).

* the same climb is feasible at 1 km and infeasible at 2.8 km, for the planner's fitness and the checker;
* a flight asked to climb past the service ceiling keeps its airspeed, never descends while the
  plan climbs, and ends NOT_FLYABLE with the planner blamed;
* on high_ridge (built in, climbing to 2.6 km) an aircraft-mode plan climbs only as steeply as the
  envelope at each altitude allows and is flown within the corridor.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from aircraft.airframe import load_airframe
from pipeline.config.scenario import LimitsConfig, load_scenario
from pipeline.flyability.checker import check
from pipeline.flyability.limits import judging_limits, make_fitness, scenario_limits
from pipeline.flyability.trajectory import trajectory_from_path
from pipeline.flyability.verdict import FLYABLE, NOT_FLYABLE
from pipeline.flying import fly_scenario
from pipeline.planning import plan
from pipeline.reporting import write_flight_report
from planners.path import SplineBasis

pytestmark = [pytest.mark.jsbsim, pytest.mark.slow]

CLIMB_DEG = 5.5  # inside the c172p's climb limit at 1 km (6.25 deg with margins), outside it at 2.8 km (~4.6 deg)


def _straight_climb(base_m: float, length_m: float = 6000.0, climb_deg: float = CLIMB_DEG, n: int = 200) -> np.ndarray:
    s = np.linspace(0.0, length_m, n)
    return np.column_stack([1000.0 + s, np.full(n, 5000.0), base_m + s * math.tan(math.radians(climb_deg))])


@pytest.fixture(scope="module")
def high():
    scenario = load_scenario("high_ridge")
    assert scenario.limits.mode == "aircraft" and scenario.aircraft.name == "c172p"
    return scenario


def test_a_climb_feasible_at_1_km_is_infeasible_at_2_8_km(high):
    limits = scenario_limits(high)
    assert limits.along is not None
    for base_m, feasible in ((1000.0, True), (2800.0, False)):
        samples = _straight_climb(base_m)
        flat = high.replace(terrain=_Flat(), start_m=tuple(samples[0]), goal_m=tuple(samples[-1]),
                            ceiling_m=5000.0)
        planned = check(trajectory_from_path(samples, 50.0), limits, _Flat(), source="planned")
        climbs = [v for v in planned.sustained if v.kind == "climb"]
        assert (not climbs) == feasible, (base_m, climbs)
        # the planner's fitness: the straight line through the same samples as waypoints
        basis = SplineBasis(2, 100)
        fitness = make_fitness(dataclasses.replace(flat, limits=LimitsConfig(mode="aircraft", planning_margin=1.0)),
                               dataclasses.replace(limits, planning_margin=1.0), basis)
        inner = np.array([samples[66], samples[133]]).ravel()[None, :]
        assert (fitness.terms(inner).climb[0] == 0.0) == feasible


class _Flat:
    """Flat ground at sea level, a 100 km square: only the climb is judged."""

    x_bounds_m = (0.0, 100000.0)
    y_bounds_m = (0.0, 100000.0)
    max_height_m = 0.0

    def height(self, x, y):
        return np.zeros(np.broadcast(np.asarray(x), np.asarray(y)).shape)


def test_a_climb_past_the_ceiling_keeps_airspeed_never_dives_and_blames_the_planner(high, tmp_path):
    airframe = load_airframe("c172p")
    table = airframe.envelope_table
    samples = _straight_climb(3600.0, length_m=12000.0, climb_deg=4.0)  # 3.6 -> 4.4 km, past the 4.2 km ceiling
    assert samples[-1, 2] > table.service_ceiling_m
    scenario = high.replace(terrain=_Flat(), start_m=tuple(samples[0]), goal_m=tuple(samples[-1]), ceiling_m=6000.0,
                            limits=LimitsConfig(mode="paper"))  # paper mode: the report still judges by the airframe
    flight = fly_scenario(scenario, samples, seed=1)
    columns = flight.log.columns
    z, airspeed, t = columns["z_m"], columns["airspeed_mps"], columns["t_s"]
    assert len(t) > 100
    min_speed = table.min_speed_mps_at(z)
    assert np.all(airspeed >= min_speed - 1.0), float(np.min(airspeed - min_speed))  # no stall: above the minimum speed
    assert np.min(np.diff(z)) > -0.5  # never descends (0.5 m per 50 ms log step of slack) while the plan climbs
    report = write_flight_report(tmp_path, scenario, {"samples_m": samples, "waypoints_m": None, "planner": "test"}, flight,
                                 figures=False)
    assert report["verdict"] == NOT_FLYABLE
    assert report["diagnosis"].startswith("the planner asked for climbs the aircraft cannot sustain at "), report["diagnosis"]
    assert judging_limits(scenario).along is not None


def test_high_ridge_plan_climbs_within_the_envelope_and_is_flown_in_the_corridor(high, tmp_path):
    outcome = plan(high, planner="abc", seed=1, refine="none")  # the planner's own path is what is judged here
    limits = outcome.limits
    samples = outcome.result.best_path.samples_m
    assert samples[:, 2].max() > 2400.0  # up where the 1-km envelope would over-promise the climb
    planned = check(trajectory_from_path(samples, 50.0, d1_m=outcome.result.best_path.d1_m, d2_m=outcome.result.best_path.d2_m),
                    limits, high.terrain, source="planned")
    z_mid = 0.5 * (samples[1:, 2] + samples[:-1, 2])
    climb = np.arctan2(np.diff(samples[:, 2]), np.hypot(np.diff(samples[:, 0]), np.diff(samples[:, 1])))
    assert np.all(climb <= limits.at_altitudes("max_climb_rad", z_mid) * limits.planning_margin + 1e-6)
    assert not planned.sustained
    flight = fly_scenario(high, samples, seed=1)
    report = write_flight_report(tmp_path, high, outcome, flight, figures=False)
    assert report["verdict"] == FLYABLE, report["reasons"]
    lateral = np.abs(flight.log.columns["lateral_cross_track_m"])
    vertical = np.abs(flight.log.columns["vertical_cross_track_m"])
    assert lateral.max() < limits.max_lateral_deviation_m and vertical.max() < limits.max_vertical_deviation_m
