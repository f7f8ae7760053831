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


def _wall_and_flight(offset_m: float, plan_z_m: float, wall_sx_m: float = 45.0):
    """A 500 m wall between two planned samples 300 m apart that both clear it by far, and a flight along
    the plan's polyline ``offset_m`` below it, logging its cross-track (within ``offset_m`` of the plan)."""
    import dataclasses

    from pipeline.flyability.limits import Limits
    from planners.terrain import GaussianPeaksTerrain

    terrain = GaussianPeaksTerrain((3000.0, 2000.0), np.array([[1500.0, 1000.0, 500.0, wall_sx_m, 2000.0]]))
    plan_m = np.array([[300.0, 1000.0, plan_z_m], [1350.0, 1000.0, plan_z_m], [1650.0, 1000.0, plan_z_m], [2700.0, 1000.0, plan_z_m]])
    limits = dataclasses.replace(LIMITS, min_clearance_m=30.0, max_lateral_deviation_m=25.0, max_vertical_deviation_m=15.0)
    assert isinstance(limits, Limits)
    planned = check(trajectory_from_path(plan_m, 25.0), limits, terrain, source="planned")
    t = np.arange(0.0, 96.0, 0.05)
    x = 300.0 + 25.0 * t
    flown_m = np.column_stack([x, np.full_like(t, 1000.0), np.full_like(t, plan_z_m - offset_m)])
    flight = Trajectory(t, flown_m, np.tile([25.0, 0.0, 0.0], (len(t), 1)), lateral_cross_track_m=np.zeros_like(t),
                        vertical_cross_track_m=np.full_like(t, -offset_m))
    return planned, check(flight, limits, terrain, source="flown", plan_m=plan_m)


def test_a_flight_within_1_m_of_its_plan_is_never_blamed_for_a_clearance_the_plan_breaks():
    planned, flown = _wall_and_flight(offset_m=0.8, plan_z_m=200.0)  # the plan runs through the wall between its samples
    assert any(v.kind == "clearance" for v in planned.violations)
    verdict = decide(planned=planned, flown=flown, termination="terrain_strike")
    assert verdict.verdict == NOT_FLYABLE
    assert verdict.diagnosis.startswith("the planner asked for less terrain clearance")
    assert "controller" not in verdict.diagnosis


def test_a_flight_within_its_corridor_around_a_plan_at_the_limit_names_the_margin():
    planned, flown = _wall_and_flight(offset_m=0.8, plan_z_m=530.4, wall_sx_m=600.0)  # 30.4 m over a broad ridge's top
    assert planned.violations == ()
    verdict = decide(planned=planned, flown=flown, termination="goal_reached")
    assert verdict.verdict == NOT_FLYABLE and "too close to the terrain" in verdict.reasons[0]
    assert "kept to its corridor" in verdict.diagnosis and "too little margin" in verdict.diagnosis
    assert "failed to follow" not in verdict.diagnosis
