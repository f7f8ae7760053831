"""Mission waypoints and their check (pipeline/export/mission.py): legs within the tolerance, fly-by turns, corners cut."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.config.scenario import parse_scenario
from pipeline.export.mission import _distance_to_segment, check_mission, flyby_path, mission_waypoints
from pipeline.flyability.limits import judging_limits
from pipeline.flyability.report import cruise_speed_mps

HILL = {
    "name": "hill",
    "terrain": {"kind": "gaussian", "size_m": [1200.0, 1200.0], "ceiling_m": 600.0,
                "peaks": [{"x_m": 600.0, "y_m": 600.0, "h_m": 150.0, "sx_m": 120.0, "sy_m": 120.0}]},
    "start": {"position_m": [100.0, 600.0, 100.0]},
    "goal": {"position_m": [1100.0, 600.0, 100.0]},
    "limits": {"mode": "aircraft"},
    "aircraft": {"name": "aerosonde"},
}


@pytest.fixture(scope="module")
def hill(tmp_path_factory):
    return parse_scenario(HILL, file="hill.toml", base_dir=tmp_path_factory.mktemp("hill"), source="hill.toml")


def _around_the_hill(n: int = 200) -> np.ndarray:
    """A smooth detour south of the hill at 100 m: 1 km long, bending gently (radius ~ 700 m)."""
    u = np.linspace(0.0, 1.0, n)
    return np.column_stack([100.0 + 1000.0 * u, 600.0 - 420.0 * np.sin(np.pi * u), np.full(n, 100.0)])


def _max_distance_from_legs(samples: np.ndarray, waypoints: np.ndarray) -> float:
    return max(min(_distance_to_segment(p[None], a, b)[0] for a, b in zip(waypoints[:-1], waypoints[1:])) for p in samples)


@pytest.mark.parametrize("tolerance_m", [1.0, 5.0, 25.0])
def test_legs_stay_within_the_tolerance_and_waypoints_follow_the_bends(tolerance_m):
    samples = _around_the_hill()
    waypoints = mission_waypoints(samples, tolerance_m)
    assert _max_distance_from_legs(samples, waypoints) <= tolerance_m
    np.testing.assert_array_equal(waypoints[[0, -1]], samples[[0, -1]])
    assert len(waypoints) < len(samples) / 3


def test_a_straight_path_needs_no_waypoint_between_its_ends():
    line = np.column_stack([np.linspace(0, 1000, 50), np.linspace(0, 500, 50), np.linspace(100, 200, 50)])
    assert len(mission_waypoints(line, 0.5)) == 2


def test_flyby_turns_are_arcs_at_the_radius_tangent_to_both_legs():
    waypoints = np.array([[0.0, 0.0, 100.0], [1000.0, 0.0, 100.0], [1000.0, 1000.0, 100.0]])
    position, d1, d2, owner = flyby_path(waypoints, 200.0)
    on_arc = np.linalg.norm(d2[:, :2], axis=1) > 0
    centre = np.array([800.0, 200.0])  # a left turn of 90 deg at radius 200 m
    assert np.allclose(np.linalg.norm(position[on_arc, :2] - centre, axis=1), 200.0)
    assert np.allclose(np.linalg.norm(d2[on_arc, :2], axis=1), 1.0 / 200.0)
    assert set(owner) == {1, 2}
    # the corner is cut by R (sqrt(2) - 1): the path passes 82.8 m inside the waypoint
    assert np.min(np.linalg.norm(position[:, :2] - [1000.0, 0.0], axis=1)) == pytest.approx(200.0 * (math.sqrt(2) - 1), abs=1.0)


def test_a_dense_mission_keeps_the_limits(hill):
    samples = _around_the_hill()
    mission = check_mission(mission_waypoints(samples, 2.0), hill.terrain, judging_limits(hill), planned_m=samples,
                            speed_mps=cruise_speed_mps(hill), tolerance_m=2.0)
    assert mission.ok, mission.messages
    assert mission.deviation_max_m < 10.0
    assert mission.to_dict()["keeps_limits"] is True


def test_a_too_sparse_mission_is_flagged_by_its_own_check(hill):
    # 500 m of tolerance: the detour collapses to its two ends, and the straight leg goes through the hill
    samples = _around_the_hill()
    waypoints = mission_waypoints(samples, 500.0)
    assert len(waypoints) == 2
    mission = check_mission(waypoints, hill.terrain, judging_limits(hill), planned_m=samples,
                            speed_mps=cruise_speed_mps(hill), tolerance_m=500.0)
    assert not mission.ok
    assert "this mission's leg to waypoint 1 comes to 50 m into the ground (at least 30 m needed)" in mission.messages
    assert mission.deviation_max_m > 300.0


def test_a_fly_by_turn_that_cuts_a_corner_over_a_peak_is_named_at_its_waypoint(tmp_path):
    # a narrow 50 m peak inside a 90-degree left turn, on the fly-by arc (137 m radius: 57 m inside the corner)
    # and 40 m from both legs: the polyline through the waypoints clears it by 46 m, the flown turn by 10 m
    corner = dict(HILL, terrain=dict(HILL["terrain"], peaks=[{"x_m": 410.0, "y_m": 490.0, "h_m": 50.0, "sx_m": 35.0, "sy_m": 35.0}]),
                  start={"position_m": [100.0, 450.0, 60.0]}, goal={"position_m": [450.0, 1100.0, 60.0]})
    scenario = parse_scenario(corner, file="corner.toml", base_dir=tmp_path, source="corner.toml")
    waypoints = np.array([[100.0, 450.0, 60.0], [450.0, 450.0, 60.0], [450.0, 1100.0, 60.0]])
    limits = judging_limits(scenario)
    mission = check_mission(waypoints, scenario.terrain, limits, speed_mps=cruise_speed_mps(scenario))
    assert mission.turn_radius_m == pytest.approx(1.0 / limits.max_curvature_per_m)
    assert mission.messages == ("this mission cuts the corner at waypoint 1 to 10 m above ground (at least 30 m needed)",)
