"""Reasons a person can read (pipeline/flyability/verdict.py with the words of pipeline/flyability/kinds.py): one line
per source and kind with the count, time span and worst value against its limit in people's units, every interval
still in ``violations``; the diagnosis names what the planner asked for and where; the HTML lists one reason per
``<li>``."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from pipeline.flyability.checker import check
from pipeline.flyability.kinds import kind, kinds
from pipeline.flyability.trajectory import Trajectory, trajectory_from_path
from pipeline.flyability.verdict import NOT_FLYABLE, decide, reason_groups
from pipeline.reporting import CheckRequest, make_check_report
from tests.helpers.trajectories import LIMITS, line
from tests.helpers.trajectories import FlatMap as Flat

SPEED_MPS = 25.0


def weave(periods: int = 200, wavelength_m: float = 250.0, amplitude_m: float = 20.0) -> Trajectory:
    """A sinusoidal weave y = A sin(2 pi x / wavelength) at 25 m/s along x with exact derivatives: its curvature
    A (2 pi / wavelength)^2 = 0.0126 1/m at every crest exceeds the 0.01 1/m limit for about 2 s, 2 crests per
    period."""
    w = 2 * math.pi / wavelength_m
    t = np.arange(0.0, periods * wavelength_m / SPEED_MPS + 1e-9, 0.05)
    x = SPEED_MPS * t
    p = np.column_stack([x, amplitude_m * np.sin(w * x), np.full_like(t, 300.0)])
    v = np.column_stack([np.full_like(t, SPEED_MPS), amplitude_m * w * SPEED_MPS * np.cos(w * x), 0 * t])
    a = np.column_stack([0 * t, -amplitude_m * w**2 * SPEED_MPS**2 * np.sin(w * x), 0 * t])
    return Trajectory(t, p, v, acceleration_mps2=a)


@pytest.fixture(scope="module")
def weave_report():
    return make_check_report(CheckRequest(terrain=Flat(), limits=LIMITS, flown=weave(), termination="goal_reached", figures=False))


def test_400_curvature_intervals_are_one_reason_and_400_violations(weave_report):
    report = weave_report.report
    curvature = [v for v in report["violations"]["flown"] if v["kind"] == "curvature"]
    assert len(curvature) == 400 and all(v["sustained"] for v in curvature)
    assert report["violations"]["flown"] == curvature
    (reason,) = report["reasons"]
    worst = max(v["worst"] for v in curvature)
    assert worst == pytest.approx(20.0 * (2 * math.pi / 250.0) ** 2, rel=1e-3)
    first, last = curvature[0]["t_start_s"], curvature[-1]["t_end_s"]
    assert reason == (f"flown: turns too tight: tightest turn radius {1 / worst:.0f} m, the airframe needs 100 m "
                      f"(curvature {worst:.3g} > 0.01 1/m); 400 sustained intervals at t = {first:.1f}–{last:.1f} s")
    assert reason.startswith("flown: turns too tight: tightest turn radius 79 m, the airframe needs 100 m (curvature 0.0126")


def test_the_html_lists_one_reason_per_item_and_every_interval_in_the_table(weave_report):
    page = weave_report.html
    reasons = re.search(r"<ul class='reasons'>(.*?)</ul>", page).group(1)
    items = re.findall(r"<li>(.*?)</li>", reasons)
    assert items == [r.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;") for r in weave_report.report["reasons"]]
    assert page.count("<tr class='sustained'>") == 400


def test_one_line_per_kind_strikes_first_then_the_termination():
    # 80 turns too tight, 4 dips too close to the ground, 2 below it, and a flight that ended early
    flown = weave(periods=40)
    z = np.full(len(flown), 400.0)
    for start_s in (50.0, 120.0, 200.0, 300.0):
        z[(flown.t_s >= start_s) & (flown.t_s <= start_s + 3.0)] = 300.0
    for start_s in (150.0, 250.0):
        z[(flown.t_s >= start_s) & (flown.t_s <= start_s + 0.5)] = -2.0
    limits = dataclasses.replace(LIMITS, min_clearance_m=350.0)
    # the steps in altitude keep the weave's exact (level) derivatives: no climb or descent
    flown = Trajectory(flown.t_s, np.column_stack([flown.position_m[:, :2], z]), flown.velocity_mps, flown.acceleration_mps2)
    made = make_check_report(CheckRequest(terrain=Flat(), limits=limits, flown=flown, termination="timeout", figures=False))
    reasons = made.report["reasons"]
    assert [r.split(";")[0].split(":")[:2] for r in reasons] == [
        ["flown", " terrain strike"], ["flown", " turns too tight"], ["flown", " too close to the terrain"],
        ["the flight did not reach the goal (termination", " timeout)"]]
    assert "2 intervals below ground at t = 150.0–250.5 s" in reasons[0]
    assert "80 sustained intervals" in reasons[1] and "4 sustained intervals at t = 50.0–303.0 s" in reasons[2]
    assert len(made.report["violations"]["flown"]) == 80 + 4 + 2


def strike_flight() -> Trajectory:
    """Level at 100 m over flat ground, 10 m for 5 s (too close), below ground for 0.25 s (a transient strike)."""
    flown = line(altitude_m=100.0)
    z = flown.position_m.copy()
    z[300:305, 2] = -1.5  # t = 15.00-15.20 s
    z[500:601, 2] = 10.0  # t = 25.00-30.00 s
    return Trajectory(flown.t_s, z, flown.velocity_mps)


def test_clearance_and_strike_reasons_say_above_and_below_ground_strike_first():
    flown = check(strike_flight(), LIMITS, Flat(), source="flown")
    reasons = decide(flown=flown, termination="goal_reached").reasons
    assert reasons == (
        "flown: terrain strike: hits the ground at t = 15.00 s, down to 1.5 m below ground (20.0 m above ground "
        "required); 1 interval below ground at t = 15.0–15.2 s",
        "flown: too close to the terrain: 10.0 m above ground, 20.0 m required; 1 sustained interval at t = 25.0–30.0 s",
    )
    assert not any("below the limit" in r or "above the limit" in r for r in reasons)


def test_a_strike_grazing_the_ground_is_not_worded_as_minus_zero():
    flown = line(altitude_m=100.0)
    z = flown.position_m.copy()
    z[300:340, 2] = np.linspace(5.0, -1e-4, 40)
    result = check(Trajectory(flown.t_s, z, flown.velocity_mps), LIMITS, Flat(), source="flown")
    (reason,) = decide(flown=result, termination="goal_reached").reasons
    assert "down to 0.0 m below ground" in reason and "-0.0" not in reason


@pytest.mark.parametrize(("name", "worst", "limit", "text"), [
    ("curvature", 1 / 62.0, 1 / 180.0, "tightest turn radius 62 m, the airframe needs 180 m (curvature 0.0161 > 0.00556 1/m)"),
    ("climb", math.radians(12.34), math.radians(8.0), "steepest climb 12.3 deg, the airframe sustains 8.0 deg"),
    ("descent", math.radians(9.0), math.radians(5.4), "steepest descent 9.0 deg, the airframe allows 5.4 deg"),
    ("clearance", 26.94, 50.0, "26.9 m above ground, 50.0 m required"),
    ("lateral_deviation", 112.4, 60.0, "up to 112 m off laterally (corridor 60 m)"),
    ("vertical_deviation", 7.25, 5.0, "up to 7.2 m off vertically (corridor 5.0 m)"),
])
def test_the_worst_value_in_the_units_people_use(name, worst, limit, text):
    assert kind(name).describe_worst(worst, limit) == text


def test_every_kind_has_its_words_colour_and_marker():
    assert len({k.colour for k in kinds()}) == len(kinds()) and len({k.marker for k in kinds()}) == len(kinds())
    for k in kinds():
        assert k.heading and k.describe_worst(1.0, 0.5)
        assert k.asked or k.sources == ("flown",)  # a plan can ask for every kind that applies to it


def test_an_infinite_curvature_is_a_zero_turn_radius():
    assert kind("curvature").describe_worst(math.inf, 0.01).startswith("tightest turn radius 0.0 m")


# ---------------------------------------------------------------------------------------- diagnosis


def climb_plan(z0_m: float, z1_m: float) -> Trajectory:
    """A planned path level at z0, climbing at about 20 deg to z1, level again."""
    climb_m = z1_m - z0_m
    run_m = climb_m / math.tan(math.radians(20.0))
    x = np.concatenate([np.linspace(0.0, 1000.0, 40), 1000.0 + np.linspace(0.0, run_m, 60)[1:],
                        1000.0 + run_m + np.linspace(0.0, 1000.0, 40)[1:]])
    z = np.interp(x, [0.0, 1000.0, 1000.0 + run_m, 2000.0 + run_m], [z0_m, z0_m, z1_m, z1_m])
    return trajectory_from_path(np.column_stack([x, 0 * x, z]), SPEED_MPS)


def test_the_diagnosis_names_what_the_planner_asked_for_and_at_which_altitudes():
    planned = check(climb_plan(2200.0, 2900.0), LIMITS, Flat(), source="planned")
    assert [v.kind for v in planned.sustained] == ["climb"]
    verdict = decide(planned=planned)
    assert verdict.verdict == NOT_FLYABLE
    assert verdict.diagnosis == "the planner asked for climbs the aircraft cannot sustain at 2.2–2.9 km"
    low = check(climb_plan(310.0, 480.0), LIMITS, Flat(), source="planned")
    (v,) = low.sustained
    expected = f"at {v.altitude_range_m[0]:.0f}–{v.altitude_range_m[1]:.0f} m"
    assert decide(planned=low).diagnosis == f"the planner asked for climbs the aircraft cannot sustain {expected}"
    assert 305 <= v.altitude_range_m[0] < 330 and 460 < v.altitude_range_m[1] <= 485


def test_the_diagnosis_joins_kinds_and_keeps_the_flown_cases():
    turns = dataclasses.replace(LIMITS, max_curvature_per_m=1 / 1000.0, min_clearance_m=500.0)
    planned = check(trajectory_from_path(weave(periods=4).position_m[::10], SPEED_MPS), turns, Flat(), source="planned")
    kinds = [g.kind for g in reason_groups(planned)]
    assert kinds == ["curvature", "clearance"]
    clean = check(line(), LIMITS, Flat(), source="flown")
    within = decide(planned=planned, flown=clean, termination="goal_reached").diagnosis
    assert within == ("the aircraft flew within the limits although the planner asked for turns tighter than the "
                      "aircraft can fly at 300 m and less terrain clearance than required at 300 m")
    feasible = check(line(), LIMITS, Flat(), source="planned")
    assert decide(planned=feasible, flown=clean, termination="goal_reached").diagnosis == "plan and flight within the limits"
    assert decide(planned=feasible).diagnosis == "the planned path is within the limits"
