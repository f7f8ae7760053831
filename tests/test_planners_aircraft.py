"""Aircraft-aware fitness (scale-free), limits resolution and make_fitness."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from aircraft.types import Envelope
from pipeline.errors import ConfigError
from pipeline.limits import PAPER_LIMITS, Limits, make_fitness, resolve_limits
from pipeline.scenario import LimitsConfig, load_scenario
from planners.fitness import PaperFitness
from planners.fitness_aircraft import AircraftFitness
from planners.path import SplineBasis
from planners.terrain import GaussianPeaksTerrain

BASIS = SplineBasis(4, 100)
ENVELOPE = Envelope(
    cruise_speed_mps=25.0, min_speed_mps=15.0, max_speed_mps=35.0, max_bank_rad=math.radians(30),
    min_turn_radius_m=120.0, max_climb_rad=math.radians(8), max_descent_rad=math.radians(6), min_clearance_m=40.0,
)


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


def test_resolve_limits_paper_aircraft_and_overrides():
    assert resolve_limits(LimitsConfig()) == PAPER_LIMITS
    limits = resolve_limits(LimitsConfig(mode="aircraft"), ENVELOPE)
    assert limits == Limits("aircraft", 1 / 120.0, math.radians(8), math.radians(6), 40.0)
    over = resolve_limits(LimitsConfig(mode="aircraft", max_climb_rad=0.05, min_clearance_m=10.0), ENVELOPE)
    assert over.max_climb_rad == 0.05 and over.min_clearance_m == 10.0 and over.max_curvature_per_m == 1 / 120.0
    assert resolve_limits(LimitsConfig(max_curvature_per_m=0.1)).max_curvature_per_m == 0.1
    with pytest.raises(ConfigError, match="envelope"):
        resolve_limits(LimitsConfig(mode="aircraft"))
    with pytest.raises(ConfigError, match="max_climb_rad"):
        resolve_limits(LimitsConfig(max_climb_rad=-1.0))


def test_make_fitness_by_mode():
    scenario = load_scenario("paper")
    paper = make_fitness(scenario, PAPER_LIMITS)
    assert isinstance(paper, PaperFitness) and paper.kappa_max == 0.5
    aircraft = make_fitness(scenario, resolve_limits(LimitsConfig(mode="aircraft"), ENVELOPE))
    assert isinstance(aircraft, AircraftFitness)
    assert aircraft.min_clearance_m == 40.0 and aircraft.max_descent_rad == pytest.approx(math.radians(6))
    X = np.random.default_rng(0).uniform(0, 100, (5, 12))
    assert aircraft(X).shape == (5,) and aircraft.path(X[0]).samples_m.shape == (100, 3)


def test_scenario_limits_in_aircraft_mode_use_the_airframe():
    from aircraft.airframe import load_airframe
    from pipeline.limits import scenario_limits

    scenario = load_scenario("paper")
    scenario = scenario.replace(limits=dataclasses.replace(scenario.limits, mode="aircraft"))
    envelope = load_airframe(scenario.aircraft.name).envelope
    limits = scenario_limits(scenario)
    assert limits.max_curvature_per_m == pytest.approx(1 / envelope.min_turn_radius_m)
    assert limits.min_clearance_m == envelope.min_clearance_m
