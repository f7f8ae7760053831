"""Flyability end to end on a built-in flight scenario: the aircraft-mode IPSO path flown by the NMPC in
calm air is FLYABLE, and the paper-mode path flown by the same UAV is NOT_FLYABLE with the violations
the aircraft cannot avoid.

Real chain, no mocks: ``pipeline.planning.plan`` (IPSO as written, the scenario's budget),
``pipeline.flying.fly_scenario`` (JSBSim aerosonde, NMPC, calm air), ``pipeline.flyability.report`` (checker
and verdict, judged by the airframe's limits). One fixed seed; uav_hills is a 1.9 km trip.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pipeline.config.scenario import load_scenario
from pipeline.flyability.limits import judging_limits
from pipeline.flyability.verdict import FLYABLE
from pipeline.flying import fly_scenario
from pipeline.planning import plan
from pipeline.reporting import write_flight_report

pytestmark = [pytest.mark.jsbsim, pytest.mark.slow]

SEED = 1


def _plan_and_fly(scenario, tmp_path, mode: str):
    scenario = scenario.replace(limits=dataclasses.replace(scenario.limits, mode=mode))
    outcome = plan(scenario, planner="ipso", seed=SEED, refine="none")  # IPSO as written: its own path
    flight = fly_scenario(scenario, outcome.result.best_path.samples_m, seed=SEED)
    report = write_flight_report(tmp_path / mode, scenario, outcome, flight, figures=False)
    return scenario, outcome, report


@pytest.fixture(scope="module")
def hills():
    scenario = load_scenario("uav_hills")
    assert scenario.aircraft.name == "aerosonde" and scenario.controller.name == "nmpc"
    assert scenario.wind.speed_mps == 0.0 and scenario.wind.turbulence == "none"
    assert scenario.limits.mode == "aircraft" and scenario.planner.name == "ipso"
    return scenario


def test_aircraft_mode_ipso_path_flown_by_the_nmpc_is_flyable(hills, tmp_path):
    scenario, outcome, report = _plan_and_fly(hills, tmp_path, "aircraft")
    terms = outcome.result.best_terms
    assert terms["curvature"] == terms["climb"] == terms["collision"] == 0.0  # planned feasible
    assert report["termination"] == "goal_reached"
    assert report["violations"]["planned"] == []
    assert not [v for v in report["violations"]["flown"] if v["sustained"]]
    assert report["verdict"] == FLYABLE
    flown = report["checks"]["flown"]
    limits = judging_limits(scenario)
    assert flown["min_clearance_m"] >= limits.min_clearance_m * (1 - flown["tolerance"])
    assert flown["max_descent_rad"] <= limits.max_descent_rad * (1 + flown["tolerance"])


def test_paper_mode_ipso_path_flown_by_the_uav_shows_the_violations(hills, tmp_path):
    scenario, outcome, report = _plan_and_fly(hills, tmp_path, "paper")
    assert report["limits"]["mode"] == "aircraft"  # judged by the aerosonde's envelope
    assert report["planning_limits"]["mode"] == "paper"
    assert report["verdict"] != FLYABLE and report["verdict"] == "NOT_FLYABLE"
    flown_kinds = {v["kind"] for v in report["violations"]["flown"] if v["sustained"]}
    planned_kinds = {v["kind"] for v in report["violations"]["planned"]}
    # the paper's fitness has no clearance: its path skims the hills, and the UAV flying it does too
    assert "clearance" in flown_kinds and "clearance" in planned_kinds
    limits = judging_limits(scenario)
    assert report["checks"]["flown"]["min_clearance_m"] < limits.min_clearance_m
    worst = min(v["worst"] for v in report["violations"]["flown"] if v["kind"] == "clearance")
    assert np.isfinite(worst) and worst < limits.min_clearance_m
