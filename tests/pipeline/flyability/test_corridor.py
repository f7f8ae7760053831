"""The corridor around the plan (lateral_deviation, vertical_deviation): judged on flown trajectories only, from the
log's cross-track columns or measured against the planned path, skipped without a plan; the measured distances agree
with the flight's own projection (flight/reference.py) and scale to long logs."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest

from flight.reference import reference_from_samples
from pipeline.flyability.checker import check
from pipeline.flyability.kinds import FROM_PLAN, LOGGED, kinds, violation_columns
from pipeline.flyability.trajectory import Trajectory, plan_deviation_m
from pipeline.flyability.verdict import FLYABLE, NOT_FLYABLE
from pipeline.reporting import CheckRequest, make_check_report
from tests.helpers.trajectories import LIMITS
from tests.helpers.trajectories import FlatMap as Flat

SPEED_MPS = 25.0
ALTITUDE_M = 300.0
CORRIDOR = dataclasses.replace(LIMITS, max_lateral_deviation_m=60.0, max_vertical_deviation_m=30.0)
DEVIATIONS = ("lateral_deviation", "vertical_deviation")


def plan() -> Trajectory:
    """A straight level plan along x, timed at 25 m/s (exact derivatives)."""
    t = np.arange(0.0, 70.0, 0.05)
    p = np.column_stack([SPEED_MPS * t, 0 * t, np.full_like(t, ALTITUDE_M)])
    return Trajectory(t, p, np.tile([SPEED_MPS, 0.0, 0.0], (len(t), 1)), acceleration_mps2=np.zeros_like(p))


RAMP_S = 10.0


def offset_profile(t: np.ndarray, offset_m: float, hold=(30.0, 40.0), ramp_s: float = RAMP_S):
    """``offset_m`` held over ``hold`` (10 s), reached and left by cosine ramps of ``ramp_s`` (a 100 m lateral
    ramp turns at most at 0.0079 1/m, inside the limit); returns the offset and its time derivative."""
    t0, t1 = hold
    up = (t >= t0 - ramp_s) & (t < t0)
    down = (t > t1) & (t <= t1 + ramp_s)
    value = np.where((t >= t0) & (t <= t1), offset_m, 0.0)
    rate = np.zeros_like(t)
    value[up] = 0.5 * offset_m * (1 - np.cos(math.pi * (t[up] - (t0 - ramp_s)) / ramp_s))
    rate[up] = 0.5 * offset_m * math.pi / ramp_s * np.sin(math.pi * (t[up] - (t0 - ramp_s)) / ramp_s)
    value[down] = 0.5 * offset_m * (1 + np.cos(math.pi * (t[down] - t1) / ramp_s))
    rate[down] = -0.5 * offset_m * math.pi / ramp_s * np.sin(math.pi * (t[down] - t1) / ramp_s)
    return value, rate


def flight(*, lateral_m: float = 0.0, vertical_m: float = 0.0, logged: bool) -> Trajectory:
    """A 20 Hz flight along the plan, ``lateral_m`` to its left and ``vertical_m`` above it for 10 s."""
    t = np.arange(0.0, 70.0, 0.05)
    y, vy = offset_profile(t, lateral_m)
    dz, vz = offset_profile(t, vertical_m)
    p = np.column_stack([SPEED_MPS * t, y, ALTITUDE_M + dz])
    v = np.column_stack([np.full_like(t, SPEED_MPS), vy, vz])
    cross = {"lateral_cross_track_m": y, "vertical_cross_track_m": dz} if logged else {}
    return Trajectory(t, p, v, **cross)


def report(flown: Trajectory, *, planned: Trajectory | None, limits=CORRIDOR) -> dict:
    return make_check_report(CheckRequest(terrain=Flat(), limits=limits, planned=planned, flown=flown,
                             termination="goal_reached", figures=False)).report


@pytest.mark.parametrize("logged", [True, False], ids=["logged-cross-track", "measured-against-the-plan"])
def test_a_flight_100_m_off_the_plan_for_10_s_did_not_follow_it(logged):
    made = report(flight(lateral_m=100.0, logged=logged), planned=plan())
    (violation,) = [v for v in made["violations"]["flown"] if v["kind"] == "lateral_deviation"]
    assert violation["sustained"] and violation["unit"] == "m"
    assert violation["worst"] == pytest.approx(100.0, abs=0.3) and violation["limit"] == 60.0
    beyond_60_m_s = RAMP_S * (1 - math.acos(1 - 2 * 0.6) / math.pi)  # of each cosine ramp to 100 m
    assert violation["duration_s"] == pytest.approx(10.0 + 2 * beyond_60_m_s, abs=0.1)  # the hold and the ramps
    assert made["violations"]["flown"] == [violation]  # the ramps stay inside the turn and climb limits
    assert made["violations"]["planned"] == []
    assert made["verdict"] == NOT_FLYABLE
    (reason,) = made["reasons"]
    assert reason.startswith("flown: did not follow the plan: up to 100 m off laterally (corridor 60 m); "
                             "1 sustained interval at t = ")
    assert made["checks"]["flown"]["deviation_from"] == (LOGGED if logged else FROM_PLAN)
    assert made["checks"]["flown"]["max_lateral_deviation_m"] == pytest.approx(100.0, abs=0.3)
    assert made["diagnosis"] == "the plan was feasible but the controller or aircraft failed to follow it"


def test_a_flight_50_m_below_the_plan_breaks_the_vertical_corridor():
    steep_enough = dataclasses.replace(CORRIDOR, max_climb_rad=math.radians(20.0), max_descent_rad=math.radians(20.0))
    made = report(flight(vertical_m=-50.0, logged=False), planned=plan(), limits=steep_enough)
    assert [v["kind"] for v in made["violations"]["flown"]] == ["vertical_deviation"]
    (reason,) = made["reasons"]
    assert reason.startswith("flown: did not follow the plan: up to 50 m off vertically (corridor 30 m); ")


def test_without_a_plan_there_is_no_deviation_kind_and_the_summary_says_why():
    made = report(flight(lateral_m=100.0, logged=False), planned=None)
    assert not [v for v in made["violations"]["flown"] if v["kind"] in DEVIATIONS]
    assert made["verdict"] == FLYABLE
    summary = made["checks"]["flown"]
    assert set(summary["skipped_kinds"]) == set(DEVIATIONS)
    assert "no plan known" in summary["skipped_kinds"]["lateral_deviation"]
    assert summary["max_lateral_deviation_m"] is None and summary["deviation_from"] is None


def test_logged_cross_track_is_used_without_a_planned_path():
    # our own logs carry the distance to the path the flight followed: the plan is known
    made = report(flight(lateral_m=100.0, logged=True), planned=None)
    assert [v["kind"] for v in made["violations"]["flown"]] == ["lateral_deviation"]
    assert made["checks"]["flown"]["deviation_from"] == LOGGED


def test_a_planned_check_never_has_deviation_violations():
    far = flight(lateral_m=500.0, vertical_m=-200.0, logged=True)
    result = check(far, CORRIDOR, Flat(), source="planned", plan_m=plan().position_m)
    assert not [v for v in result.violations if v.kind in DEVIATIONS]
    assert result.skipped == ()  # not skipped: the corridor does not apply to the plan itself
    assert all(not column.startswith("planned_") or not column.endswith("_deviation") for column in violation_columns())
    assert {"flown_lateral_deviation", "flown_vertical_deviation"} <= set(violation_columns())
    assert len(violation_columns()) == sum(len(k.sources) for k in kinds())


def test_the_default_corridor_is_infinite_and_changes_no_verdict():
    made = report(flight(lateral_m=100.0, logged=True), planned=plan(), limits=LIMITS)
    assert made["verdict"] == FLYABLE and made["violations"]["flown"] == []
    assert made["limits"]["max_lateral_deviation_m"] is None  # inf: no corridor, null in report.json
    assert made["checks"]["flown"]["max_lateral_deviation_m"] == pytest.approx(100.0, abs=0.3)


def helix_samples(n: int = 300) -> np.ndarray:
    phi = np.linspace(0.0, 1.6 * np.pi, n)
    return np.column_stack([400.0 * np.cos(phi), 400.0 * np.sin(phi), 200.0 + 60.0 * phi])


def test_measured_deviations_agree_with_the_flights_own_projection():
    """plan_deviation_m measures what the flight logs as |lateral_cross_track_m| and |vertical_cross_track_m|."""
    samples = helix_samples()
    reference = reference_from_samples(samples)
    rng = np.random.default_rng(3)
    s = np.sort(rng.uniform(5.0, reference.length_m - 5.0, 300))
    points = reference.at(s)
    tangent_h = points.tangent[:, :2] / np.linalg.norm(points.tangent[:, :2], axis=1, keepdims=True)
    left = np.column_stack([-tangent_h[:, 1], tangent_h[:, 0], np.zeros(len(s))])
    flown = points.position_m + rng.uniform(-80, 80, (len(s), 1)) * left + rng.uniform(-40, 40, (len(s), 1)) * [0, 0, 1]
    lateral, vertical = plan_deviation_m(flown, samples)
    projections = [reference.project(p) for p in flown]
    assert np.allclose(lateral, [abs(q.lateral_m) for q in projections], atol=0.3)
    assert np.allclose(vertical, [abs(q.vertical_m) for q in projections], atol=0.3)


def test_measured_deviation_on_a_level_arc_is_exact_and_scales_to_long_logs():
    phi = np.linspace(0.0, np.pi, 500)
    arc = np.column_stack([1000.0 * np.cos(phi), 1000.0 * np.sin(phi), np.full_like(phi, 500.0)])
    n = 100_000
    angle = np.linspace(0.0, np.pi, n)
    radius = 1000.0 + 50.0 * np.sin(7 * angle)
    flown = np.column_stack([radius * np.cos(angle), radius * np.sin(angle), 500.0 + 20.0 * np.cos(3 * angle)])
    start = time.perf_counter()
    lateral, vertical = plan_deviation_m(flown, arc)
    assert time.perf_counter() - start < 10.0  # about 0.3 s: a k-d tree, no Python loop over samples
    chord_sagitta_m = 1000.0 * (1 - math.cos(0.5 * np.pi / 499))  # the polyline cuts the arc's corners
    assert np.allclose(lateral, np.abs(radius - 1000.0), atol=chord_sagitta_m + 0.3)
    assert np.allclose(vertical, np.abs(20.0 * np.cos(3 * angle)), atol=1e-9)


def test_degenerate_plans():
    point = np.array([[0.0, 0.0, 100.0], [0.0, 0.0, 100.0]])
    lateral, vertical = plan_deviation_m(np.array([[3.0, 4.0, 90.0]]), point)
    assert lateral[0] == pytest.approx(5.0) and vertical[0] == pytest.approx(10.0)
    vertical_line = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 100.0]])
    lateral, vertical = plan_deviation_m(np.array([[6.0, 8.0, 50.0]]), vertical_line)
    assert lateral[0] == pytest.approx(10.0) and vertical[0] == pytest.approx(0.0)
    with pytest.raises(ValueError):
        plan_deviation_m(np.zeros((3, 3)), np.zeros((0, 3)))
