"""Aircraft-aware fitness (scale-free), limits resolution and make_fitness."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from aircraft.types import Envelope
from pipeline.errors import ConfigError
from pipeline.flyability.limits import PAPER_LIMITS, Limits, make_fitness, resolve_limits
from pipeline.config.scenario import LimitsConfig, load_scenario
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
    from pipeline.flyability.limits import scenario_limits

    scenario = load_scenario("paper")
    scenario = scenario.replace(limits=dataclasses.replace(scenario.limits, mode="aircraft"))
    envelope = load_airframe(scenario.aircraft.name).envelope
    limits = scenario_limits(scenario)
    assert limits.max_curvature_per_m == pytest.approx(1 / envelope.min_turn_radius_m)
    assert limits.min_clearance_m == envelope.min_clearance_m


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
    fitness = _flat_fitness()
    assert fitness.map_inset_m == pytest.approx(20.0)  # the clearance: the start is 100 m from the edge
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
                              max_climb_rad=1.0, max_descent_rad=1.0, min_clearance_m=50.0)
    assert fitness.map_inset_m == pytest.approx(5.0)


def test_planning_margin_tightens_the_turn_climb_and_clearance_limits():
    plain, margin = _flat_fitness(max_climb_rad=math.radians(10.0)), _flat_fitness(max_climb_rad=math.radians(10.0), planning_margin=0.8)
    # a straight climb of ~9.5 deg: within the limit, beyond 80 % of it
    ramp = np.array([[100.0, 100.0 + 160.0 * j, 100.0 + 160.0 * j * math.tan(math.radians(9.5))] for j in range(1, 5)]).reshape(1, -1)
    fit = AircraftFitness(plain.terrain, (100.0, 100.0, 100.0), (100.0, 900.0, 100.0 + 800.0 * math.tan(math.radians(9.5))),
                          BASIS, max_curvature_per_m=0.1, max_climb_rad=math.radians(10.0), max_descent_rad=1.0)
    tight = dataclasses.replace(fit, planning_margin=0.8)
    assert fit.terms(ramp).climb[0] == 0.0 and tight.terms(ramp).climb[0] >= tight.violation_weight
    # clearance: planned at min_clearance / margin
    assert margin.planned_clearance_m == pytest.approx(25.0) and plain.planned_clearance_m == 20.0
    low_plain, low_margin = (dataclasses.replace(f, start_m=(100.0, 100.0, 22.0), goal_m=(100.0, 900.0, 22.0)) for f in (plain, margin))
    level = _line_x(100.0, 22.0)  # 22 m over flat ground: beyond 20 m, below 20 / 0.8 = 25 m
    assert low_plain.terms(level).collision[0] == 0.0 and low_margin.terms(level).collision[0] >= margin.violation_weight
    with pytest.raises(ValueError, match="planning_margin"):
        _flat_fitness(planning_margin=0.0)
    with pytest.raises(ValueError, match="planning_margin"):
        _flat_fitness(planning_margin=1.2)


def test_limits_planning_margin_default_override_and_paper_mode():
    from pipeline.flyability.limits import DEFAULT_PLANNING_MARGIN

    assert resolve_limits(LimitsConfig(mode="aircraft"), ENVELOPE).planning_margin == DEFAULT_PLANNING_MARGIN
    assert resolve_limits(LimitsConfig(mode="aircraft", planning_margin=0.75), ENVELOPE).planning_margin == 0.75
    assert PAPER_LIMITS.planning_margin == 1.0
    with pytest.raises(ConfigError, match="planning_margin"):
        resolve_limits(LimitsConfig(planning_margin=0.9))  # paper mode has the paper's fitness


def test_scenario_planning_margin_key_reaches_the_fitness(tmp_path):
    from pipeline.flyability.limits import scenario_limits

    text = (Path_of_builtin("uav_hills").read_text().replace('mode = "aircraft"', 'mode = "aircraft"\nplanning_margin = 0.8'))
    file = tmp_path / "hills.toml"
    file.write_text(text)
    scenario = load_scenario(file)
    fitness = make_fitness(scenario, scenario_limits(scenario))
    assert fitness.planning_margin == 0.8 and fitness.ceiling_m == scenario.ceiling_m
    file.write_text(text.replace("planning_margin = 0.8", "planning_margin = 1.5"))
    with pytest.raises(ConfigError, match="planning_margin"):
        load_scenario(file)


def Path_of_builtin(name: str):
    from pathlib import Path

    import pipeline.config.scenarios

    return Path(pipeline.config.scenarios.__file__).with_name(f"{name}.toml")
