"""The aircraft-aware fitness (planners/fitness_aircraft.py): scale-free terms, graded violations, the map's edge,
the ceiling and the planning margin."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from planners.fitness_aircraft import AircraftFitness
from planners.path import SplineBasis
from planners.terrain import GaussianPeaksTerrain

BASIS = SplineBasis(4, 100)


def _fitness(scale: float, **limits):
    peaks = np.array([[500, 500, 200, 120, 150], [300, 700, 150, 80, 80]]) * np.array([scale, scale, scale, scale, scale]) / 1.0
    terrain = GaussianPeaksTerrain((1000.0 * scale, 1000.0 * scale), peaks)
    values = dict(max_curvature_per_m=1 / 150.0, max_climb_rad=math.radians(10), max_descent_rad=math.radians(8), min_clearance_m=30.0)
    values.update(limits)
    values["max_curvature_per_m"] /= scale
    values["min_clearance_m"] *= scale
    return AircraftFitness(terrain, (50.0 * scale, 50.0 * scale, 100.0 * scale), (950.0 * scale, 950.0 * scale, 150.0 * scale), BASIS, **values)


def _paths(scale: float) -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.uniform([0, 0, 0] * 4, [1000, 1000, 500] * 4, size=(40, 12)) * scale


def test_scale_free_same_path_scaled_by_ten_gives_the_same_cost():
    small, large = _fitness(1.0), _fitness(10.0)
    a, b = small.terms(_paths(1.0)), large.terms(_paths(10.0))
    for name in ("length", "curvature", "climb", "collision"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-9, atol=1e-12)
    assert np.ptp(a.total) > 0


def test_straight_line_has_unit_length_and_no_curvature_or_climb_cost():
    fitness = _fitness(1.0)
    start, goal = np.array(fitness.start_m), np.array(fitness.goal_m)
    line = np.array([start + (goal - start) * j / 5 for j in range(1, 5)])
    terms = fitness.terms(line.reshape(1, -1))
    assert terms.length[0] == pytest.approx(1.0)
    assert terms.curvature[0] == 0.0 and terms.climb[0] == 0.0


def test_any_violated_limit_outweighs_length():
    terrain = GaussianPeaksTerrain((1000.0, 1000.0), np.zeros((0, 5)))  # flat ground
    fitness = AircraftFitness(
        terrain, (0.0, 0.0, 100.0), (1000.0, 0.0, 100.0), BASIS,
        max_curvature_per_m=1 / 100.0, max_climb_rad=math.radians(10), max_descent_rad=math.radians(10), min_clearance_m=50.0,
    )
    straight = np.array([[200, 0, 100, 400, 0, 100, 600, 0, 100, 800, 0, 100]], float)
    detour = np.array([[200, 300, 100, 400, 450, 100, 600, 450, 100, 800, 300, 100]], float)  # gentle, longer
    steep = straight.copy()
    steep[0, 5] = 130.0  # a small bump: ~ 9-10 deg climb segments, just over the limit somewhere
    assert fitness(straight)[0] == pytest.approx(1.0)
    assert fitness(detour)[0] > 1.0 and fitness(detour)[0] < fitness.violation_weight  # feasible, longer
    t = fitness.terms(steep)
    assert t.climb[0] > 0 or t.curvature[0] > 0
    assert fitness(steep)[0] > fitness(detour)[0]
    assert fitness(steep)[0] - fitness.terms(steep).length[0] >= fitness.violation_weight


def test_collision_term_grows_with_penetration_depth():
    terrain = GaussianPeaksTerrain((1000.0, 1000.0), [[500.0, 0.0, 300.0, 200.0, 200.0]])
    fitness = AircraftFitness(
        terrain, (0.0, 0.0, 350.0), (1000.0, 0.0, 350.0), BASIS,
        max_curvature_per_m=1.0, max_climb_rad=1.5, max_descent_rad=1.5, min_clearance_m=50.0,
    )
    line = lambda z: np.array([[200, 0, z, 400, 0, z, 600, 0, z, 800, 0, z]], float)  # noqa: E731
    costs = [fitness.terms(line(z)).collision[0] for z in (400.0, 340.0, 300.0, 200.0, 100.0)]
    assert costs[0] == 0.0  # 400 m over a 300 m peak: above the 50 m floor
    assert all(b > a for a, b in zip(costs, costs[1:]))
    assert costs[1] >= fitness.violation_weight


# --- the map's edge, the ceiling and the planning margin ------------------------------------------

def _flat_fitness(**kwargs):
    terrain = GaussianPeaksTerrain((1000.0, 1000.0), np.zeros((0, 5)))  # flat ground at 0
    values = dict(max_curvature_per_m=1 / 10.0, max_climb_rad=1.2, max_descent_rad=1.2, min_clearance_m=20.0)
    values.update(kwargs)
    return AircraftFitness(terrain, (100.0, 100.0, 100.0), (100.0, 900.0, 100.0), BASIS, **values)


def _line_x(x_m: float, z_m: float = 100.0) -> np.ndarray:
    """Waypoints on the line x = x_m (start and goal at x = 100): a bulge towards x_m."""
    return np.array([[x_m, 260.0, z_m, x_m, 420.0, z_m, x_m, 580.0, z_m, x_m, 740.0, z_m]], float)


def test_leaving_the_map_is_a_collision_graded_by_the_distance_outside():
    fitness = _flat_fitness(lateral_inset_m=20.0)
    assert fitness.map_inset_m == pytest.approx(20.0)  # the inset: the start is 100 m from the edge
    inside = fitness.terms(_line_x(60.0))
    assert inside.collision[0] == 0.0
    costs = [fitness.terms(_line_x(x)).collision[0] for x in (10.0, 0.0, -30.0, -100.0)]
    assert costs[0] >= fitness.violation_weight  # within the inset band: outside the planned map
    assert all(b > a for a, b in zip(costs, costs[1:]))
    # the same distance outside counts as the same depth below the floor
    points = np.array([[[-15.0, 500.0, 100.0], [500.0, 500.0, 5.0]]])
    np.testing.assert_allclose(fitness.outside_m(points)[0, 0], 35.0)
    assert fitness.outside_m(points)[0, 1] == 0.0


def test_above_the_ceiling_is_a_collision_and_no_ceiling_means_none():
    capped, open_sky = _flat_fitness(ceiling_m=300.0), _flat_fitness()
    low, high, higher = _line_x(100.0, 250.0), _line_x(100.0, 450.0), _line_x(100.0, 600.0)
    assert capped.terms(low).collision[0] == 0.0
    assert capped.terms(high).collision[0] >= capped.violation_weight
    assert capped.terms(higher).collision[0] > capped.terms(high).collision[0]
    assert open_sky.terms(higher).collision[0] == 0.0


def test_map_inset_shrinks_to_the_ends_distance_from_the_edge():
    terrain = GaussianPeaksTerrain((1000.0, 1000.0), np.zeros((0, 5)))
    fitness = AircraftFitness(terrain, (5.0, 100.0, 100.0), (900.0, 900.0, 100.0), BASIS, max_curvature_per_m=0.1,
                              max_climb_rad=1.0, max_descent_rad=1.0, min_clearance_m=50.0, lateral_inset_m=50.0)
    assert fitness.map_inset_m == pytest.approx(5.0)
    assert dataclasses.replace(fitness, lateral_inset_m=0.0).map_inset_m == 0.0


def test_planning_margin_tightens_the_turn_and_climb_limits_and_the_vertical_margin_the_clearance():
    plain, margin = _flat_fitness(max_climb_rad=math.radians(10.0)), _flat_fitness(max_climb_rad=math.radians(10.0), vertical_margin_m=5.0)
    # a straight climb of ~9.5 deg: within the limit, beyond 80 % of it
    ramp = np.array([[100.0, 100.0 + 160.0 * j, 100.0 + 160.0 * j * math.tan(math.radians(9.5))] for j in range(1, 5)]).reshape(1, -1)
    fit = AircraftFitness(plain.terrain, (100.0, 100.0, 100.0), (100.0, 900.0, 100.0 + 800.0 * math.tan(math.radians(9.5))),
                          BASIS, max_curvature_per_m=0.1, max_climb_rad=math.radians(10.0), max_descent_rad=1.0)
    tight = dataclasses.replace(fit, planning_margin=0.8)
    assert fit.terms(ramp).climb[0] == 0.0 and tight.terms(ramp).climb[0] >= tight.violation_weight
    # clearance: planned at min_clearance + the vertical margin
    assert margin.planned_clearance_m == pytest.approx(25.0) and plain.planned_clearance_m == 20.0
    low_plain, low_margin = (dataclasses.replace(f, start_m=(100.0, 100.0, 22.0), goal_m=(100.0, 900.0, 22.0)) for f in (plain, margin))
    level = _line_x(100.0, 22.0)  # 22 m over flat ground: beyond 20 m, below 20 + 5 = 25 m
    assert low_plain.terms(level).collision[0] == 0.0 and low_margin.terms(level).collision[0] >= margin.violation_weight
    with pytest.raises(ValueError, match="planning_margin"):
        _flat_fitness(planning_margin=0.0)
    with pytest.raises(ValueError, match="planning_margin"):
        _flat_fitness(planning_margin=1.2)
