"""NLP refinement (planners/refine.py): bad paths come out flyable by the project's planned-path checker.

The checker (pipeline.flyability.checker, as a report runs it on path.json's samples) is the judge,
not the refinement's own constraints: docs/algorithms.md, "Refinement".
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.config.scenario import load_scenario
from pipeline.flyability.checker import check
from pipeline.flyability.limits import Limits, scenario_limits
from pipeline.flyability.trajectory import planned_trajectory
from pipeline.planning import refine_problem
from planners.path import SplineBasis
from planners.refine import CHECK_FAILED, CONVERGED, NOT_CONVERGED, RefineProblem, RefineSettings, refine, straight_path, violated_limits
from planners.terrain import GridTerrain

SPEED_MPS = 25.0


def _planned_violations(path, limits: Limits, terrain) -> list[str]:
    """What the planned-path checker finds on the path's waypoints and samples (as read from path.json)."""
    trajectory = planned_trajectory(path.waypoints_m, path.samples_m, SPEED_MPS)
    return [v.kind for v in check(trajectory, limits, terrain, source="planned").violations]


def _zigzag(start, goal, z_m: float, offset_m: float, basis: SplineBasis):
    """A path whose inner waypoints swing ``offset_m`` either side of the start-goal line at ``z_m``."""
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    along = np.linspace(0, 1, basis.inner_waypoints + 2)[1:-1, None]
    inner = start + along * (goal - start)
    normal = np.array([-(goal - start)[1], (goal - start)[0], 0.0])
    normal /= np.linalg.norm(normal)
    inner += normal * offset_m * np.where(np.arange(len(inner)) % 2, 1.0, -1.0)[:, None]
    inner[:, 2] = z_m
    return basis.path(inner.ravel(), start, goal)


def test_a_tight_low_path_over_gaussian_hills_is_refined_to_a_flyable_one():
    scenario = load_scenario("uav_hills")
    limits = scenario_limits(scenario)
    problem = refine_problem(scenario, limits)
    raw = _zigzag(scenario.start_m, scenario.goal_m, z_m=40.0, offset_m=150.0, basis=SplineBasis(4, 100))
    assert {"curvature", "clearance"} <= set(_planned_violations(raw, limits, scenario.terrain))
    result = refine(raw, problem)
    assert result.status == CONVERGED and result.converged, result.message
    assert _planned_violations(result.path, limits, scenario.terrain) == []
    assert result.length_m < raw.length_m and result.iterations > 0
    np.testing.assert_allclose(result.path.samples_m[[0, -1]], [scenario.start_m, scenario.goal_m])


def _ridge_grid() -> GridTerrain:
    x, y = np.arange(0.0, 2001.0, 50.0), np.arange(0.0, 1501.0, 50.0)
    xx, yy = np.meshgrid(x, y)
    z = 20.0 + 90.0 * np.exp(-(((xx - 1000.0) / 220.0) ** 2)) * (1.0 + 0.2 * np.sin(yy / 300.0))
    return GridTerrain(x_m=x, y_m=y, z_m=z)


def test_a_path_through_a_dem_ridge_is_refined_to_a_flyable_one():
    terrain = _ridge_grid()
    limits = Limits(mode="aircraft", max_curvature_per_m=1 / 140.0, max_climb_rad=math.radians(10.0),
                    max_descent_rad=math.radians(6.0), min_clearance_m=30.0, planning_margin=0.9)
    problem = RefineProblem(terrain, (100.0, 300.0, 80.0), (1900.0, 1200.0, 90.0), limits.max_curvature_per_m,
                            limits.max_climb_rad, limits.max_descent_rad, limits.min_clearance_m, ceiling_m=400.0, margin=0.9)
    raw = _zigzag(problem.start_m, problem.goal_m, z_m=70.0, offset_m=120.0, basis=SplineBasis(4, 100))
    assert "clearance" in _planned_violations(raw, limits, terrain)
    result = refine(raw, problem)
    assert result.converged, result.message
    assert _planned_violations(result.path, limits, terrain) == []


def test_warm_start_from_the_straight_line():
    scenario = load_scenario("uav_hills")
    limits = scenario_limits(scenario)
    problem = refine_problem(scenario, limits)
    line = straight_path(problem, SplineBasis(4, 100))
    assert "the terrain clearance" in violated_limits(line, problem)  # the direct line crosses two hills
    result = refine(line, problem)
    assert result.converged, result.message
    assert violated_limits(result.path, problem) == []
    assert _planned_violations(result.path, limits, scenario.terrain) == []
    assert line.length_m <= result.length_m < 1.1 * line.length_m


def test_a_refinement_that_does_not_converge_returns_the_raw_path_and_says_why():
    # a wall across the whole map, above the ceiling: no path exists
    x, y = np.arange(0.0, 2001.0, 50.0), np.arange(0.0, 1501.0, 50.0)
    xx, _ = np.meshgrid(x, y)
    wall = GridTerrain(x_m=x, y_m=y, z_m=20.0 + 500.0 * np.exp(-(((xx - 1000.0) / 100.0) ** 2)))
    problem = RefineProblem(wall, (100.0, 700.0, 80.0), (1900.0, 700.0, 90.0), 1 / 140.0, math.radians(10.0),
                            math.radians(6.0), 30.0, ceiling_m=300.0)
    raw = _zigzag(problem.start_m, problem.goal_m, z_m=70.0, offset_m=120.0, basis=SplineBasis(4, 100))
    result = refine(raw, problem, RefineSettings(max_iterations=20, race_iterations=10))
    assert result.status in (NOT_CONVERGED, CHECK_FAILED) and not result.converged
    assert result.path is raw and result.refined_length_m is None
    assert "raw path is kept" in result.message and "closes every way" in result.cause
    assert result.attempts and not any(a.feasible for a in result.attempts)


def test_settings_and_margin_are_validated():
    with pytest.raises(ValueError, match="waypoints"):
        RefineSettings(waypoints=0)
    with pytest.raises(ValueError, match="margin"):
        RefineProblem(_ridge_grid(), (0, 0, 0), (1, 1, 1), 0.01, 0.1, 0.1, 0.0, 100.0, margin=1.5)


def test_one_built_solver_serves_other_ends_on_the_same_terrain():
    from dataclasses import replace

    from planners import refine as refine_module

    scenario = load_scenario("uav_hills")
    first = refine_problem(scenario, scenario_limits(scenario))
    start, goal = np.asarray(first.start_m), np.asarray(first.goal_m)
    second = replace(first, start_m=tuple(start + [0.0, 100.0, 10.0]), goal_m=tuple(0.5 * (start + goal) + [0.0, 0.0, 20.0]))
    results = [refine(straight_path(problem, SplineBasis(4, 100)), problem) for problem in (first, second)]
    assert refine_module._solver_key(first, SplineBasis(8, 100), RefineSettings()) == refine_module._solver_key(
        second, SplineBasis(8, 100), RefineSettings())
    for problem, result in zip((first, second), results):
        assert result.converged, result.message
        np.testing.assert_allclose(result.path.samples_m[[0, -1]], [problem.start_m, problem.goal_m])
        assert violated_limits(result.path, problem) == []


@pytest.mark.slow
def test_a_refined_long_route_keeps_its_clearance_between_samples_by_a_dense_independent_sampling():
    # 34.7 km over the Jacksboro DEM (75 m x 92 m cells): the NLP holds its constraints at one sample a cell,
    # the written path has one every 33 m; between them the terrain is checked exactly. Here the written path
    # is sampled every metre along its polyline and the bilinear terrain read at each point.
    from pipeline.planning import written_spacing_m
    from planners.path import resample

    scenario = load_scenario("jacksboro_long")
    limits = scenario_limits(scenario)
    problem = refine_problem(scenario, limits)
    result = refine(straight_path(problem, SplineBasis(4, 100)), problem)
    assert result.converged, result.message
    written = resample(result.path, written_spacing_m(limits), max_samples=20_000).samples_m
    gaps = np.linalg.norm(np.diff(written, axis=0), axis=1)
    assert gaps.max() <= 34.0
    steps = np.maximum(1, np.ceil(gaps).astype(int))
    dense = np.vstack([a + np.linspace(0.0, 1.0, k, endpoint=False)[:, None] * (b - a)
                       for a, b, k in zip(written[:-1], written[1:], steps)])
    clearance = dense[1:, 2] - scenario.terrain.height(dense[1:, 0], dense[1:, 1])
    assert clearance.min() >= limits.min_clearance_m - 1e-6
    samples_only = written[1:-1, 2] - scenario.terrain.height(written[1:-1, 0], written[1:-1, 1])
    assert samples_only.min() >= clearance.min()  # the dense sampling sees at least as low a point
