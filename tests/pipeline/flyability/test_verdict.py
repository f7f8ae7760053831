"""The verdict (pipeline/flyability/verdict.py): the rule, sustained against transient violations, a terrain
strike, the diagnosis separating planner from flight, and a flight that never started."""

from __future__ import annotations

import numpy as np

from pipeline.config.scenario import load_scenario
from pipeline.flyability.checker import check
from pipeline.flyability.limits import PAPER_LIMITS
from pipeline.flyability.trajectory import Trajectory, trajectory_from_path
from pipeline.flyability.verdict import ERROR, FLYABLE, NOT_FLYABLE, decide
from tests.helpers.trajectories import LIMITS, line
from tests.helpers.trajectories import FlatMap as Flat


def test_verdict_rule():
    clean = check(line(), LIMITS, Flat(), source="flown")
    steep_long = check(line(climb_rate_mps=6.0, climb_window=(10.0, 14.0)), LIMITS, Flat(), source="flown")
    steep_short = check(line(climb_rate_mps=6.0, climb_window=(10.0, 10.5)), LIMITS, Flat(), source="flown")
    assert decide(flown=clean, termination="goal_reached").verdict == FLYABLE
    assert decide(flown=steep_short, termination="goal_reached").verdict == FLYABLE  # transient only
    long_verdict = decide(flown=steep_long, termination="goal_reached")
    assert long_verdict.verdict == NOT_FLYABLE
    assert long_verdict.reasons[0].startswith("flown: climbs too steep: ")
    assert "1 sustained interval at t = " in long_verdict.reasons[0]
    timeout = decide(flown=clean, termination="timeout")
    assert timeout.verdict == NOT_FLYABLE and "timeout" in timeout.reasons[0]
    assert decide(error="fly failed: boom").verdict == ERROR
    # a terrain strike ends a real flight, however short
    dip = line(altitude_m=100.0)
    z = dip.position_m.copy()
    z[300:305, 2] = -1.0
    strike = check(Trajectory(dip.t_s, z, dip.velocity_mps), LIMITS, Flat(), source="flown")
    assert all(not v.sustained for v in strike.violations if v.kind == "clearance")
    assert decide(flown=strike, termination="goal_reached").verdict == NOT_FLYABLE
    # diagnosis separates planner from flight
    planned_bad = check(line(climb_rate_mps=6.0, climb_window=(10.0, 14.0)), LIMITS, Flat(), source="planned")
    assert "planner asked" in decide(planned=planned_bad, flown=steep_long, termination="goal_reached").diagnosis
    assert "failed to follow" in decide(planned=clean, flown=steep_long, termination="goal_reached").diagnosis
    assert decide(planned=planned_bad).basis == "planned"
    # a log judged alone blames neither the planner nor the controller
    assert decide(flown=steep_long, termination="goal_reached").diagnosis == (
        "no plan was given: the flight broke the limits, whether or not a plan asked for it")
    assert decide(flown=clean, termination="goal_reached").diagnosis == "the flight within the limits (no plan given)"


def test_a_flight_that_never_started_is_not_flyable_and_keeps_the_plan_reasons():
    scenario = load_scenario("paper")
    line = np.linspace(scenario.start_m, scenario.goal_m, 50)  # straight through the peaks
    planned = check(trajectory_from_path(line, 10.0), PAPER_LIMITS, scenario.terrain, source="planned")
    verdict = decide(planned=planned, flown=None, termination="trim_failed")
    assert verdict.verdict == NOT_FLYABLE
    assert verdict.reasons[-1] == "the flight did not start (termination: trim_failed)"
    assert any(reason.startswith("planned: ") for reason in verdict.reasons[:-1])
    assert decide(planned=planned, flown=None).reasons[-1] != verdict.reasons[-1]
