"""The planned-path check agrees with the paper-mode fitness on the same spline samples.

A path whose PaperFitness has no collision term has no clearance violation at zero clearance, and
a path with a collision term has one; the checker's curvature on a planned path is the fitness's
analytic spline curvature. Tested on random paths over the built-in ``paper`` terrain.
"""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.flyability.checker import check
from pipeline.flyability.limits import PAPER_LIMITS
from pipeline.flyability.report import planned_from
from pipeline.config.scenario import load_scenario
from pipeline.flyability.trajectory import planned_trajectory, trajectory_from_path
from planners.fitness import PaperFitness
from planners.geometry import curvature
from planners.path import SplineBasis

SPEED_MPS = 20.0


@pytest.fixture(scope="module")
def paper():
    scenario = load_scenario("paper")
    fitness = PaperFitness(scenario.terrain, scenario.start_m, scenario.goal_m, SplineBasis(4, 100))
    return scenario, fitness


def random_population(scenario, rng, count):
    (x0, x1), (y0, y1) = scenario.terrain.x_bounds_m, scenario.terrain.y_bounds_m
    # Waypoints high in the airspace: the low start and goal make most paths dip into the terrain
    # somewhere, this keeps roughly half of them clear.
    lower = np.tile([x0, y0, 0.6 * scenario.ceiling_m], 4)
    upper = np.tile([x1, y1, scenario.ceiling_m], 4)
    return rng.uniform(lower, upper, size=(count, 12))


def test_clearance_violation_iff_paper_collision_term(paper):
    scenario, fitness = paper
    X = random_population(scenario, np.random.default_rng(2026), 400)
    terms = fitness.terms(X)
    samples = fitness.sample(X)
    collides = terms.collision > 0
    assert 0.1 < collides.mean() < 0.9  # both outcomes are well represented
    for i in range(len(X)):
        trajectory = trajectory_from_path(samples.points_m[i], SPEED_MPS, d1_m=samples.d1_m[i], d2_m=samples.d2_m[i])
        assert len(trajectory) == samples.points_m.shape[1]  # the same samples, none dropped
        result = check(trajectory, PAPER_LIMITS, scenario.terrain, source="planned")
        clearance = [v for v in result.violations if v.kind == "clearance"]
        assert bool(clearance) == bool(collides[i]), f"path {i}"
        assert all(v.terrain_strike for v in clearance)  # zero clearance: below the floor is below ground


def test_planned_curvature_is_the_fitness_curvature(paper):
    scenario, fitness = paper
    X = random_population(scenario, np.random.default_rng(7), 20)
    samples = fitness.sample(X)
    kappa = curvature(samples.d1_m, samples.d2_m)
    for i in range(len(X)):
        path = fitness.path(X[i])
        result = check(planned_from(path, SPEED_MPS), PAPER_LIMITS, scenario.terrain)
        assert result.derivative_method == "exact"
        assert np.allclose(result.curvature_per_m, kappa[i], rtol=1e-9, atol=1e-12)
        flagged = np.zeros(len(kappa[i]), dtype=bool)
        for v in result.violations:
            if v.kind == "curvature":
                flagged[v.i_start : v.i_end + 1] = True
        assert np.array_equal(flagged, kappa[i] > PAPER_LIMITS.max_curvature_per_m)


def test_path_json_round_trip_recovers_exact_derivatives(paper):
    scenario, fitness = paper
    x = random_population(scenario, np.random.default_rng(3), 1)[0]
    path = fitness.path(x)
    exact = planned_from(path, SPEED_MPS)
    # As read back from path.json: lists of floats, derivatives rebuilt from the waypoints.
    rebuilt = planned_trajectory(path.waypoints_m.tolist(), path.samples_m.tolist(), SPEED_MPS)
    assert np.allclose(rebuilt.acceleration_mps2, exact.acceleration_mps2, rtol=1e-9, atol=1e-9)
    # Samples that are not of that spline fall back to an arc-length spline through them.
    fallback = planned_trajectory(None, path.samples_m, SPEED_MPS)
    k_exact = check(exact, PAPER_LIMITS, scenario.terrain).curvature_per_m
    k_fallback = check(fallback, PAPER_LIMITS, scenario.terrain).curvature_per_m
    assert np.median(np.abs(k_fallback - k_exact) / k_exact) < 0.05
