"""The paper's fitness (planners/fitness.py): vectorized vs the scalar oracle, the readings of its ambiguities by
hand, the three selectable readings of its curvature accumulation, and its bitwise pieces."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.fitness import (
    CURVATURE_READINGS,
    PAPER_KAPPA_MAX,
    PAPER_THETA_MAX_RAD,
    PaperFitness,
    climb_penalty,
    collision_penalty,
    curvature_penalty,
)
from planners.fitness_oracle import oracle_population, oracle_terms
from planners.path import SplineBasis
from planners.terrain import GaussianPeaksTerrain, random_peaks

TERMS = ("total", "length", "curvature", "climb", "collision")


@pytest.fixture(scope="module")
def paper_terrain() -> GaussianPeaksTerrain:
    rng = np.random.default_rng(37)
    return GaussianPeaksTerrain((100.0, 100.0), random_peaks(20, (20.0, 80.0), (6.0, 14.0), (100.0, 100.0), rng))


def _population(rng, count: int) -> np.ndarray:
    """Random paths of three kinds: anywhere in the box (most collide), high (none collide), zig-zags."""
    anywhere = rng.uniform([0, 0, 0], [100, 100, 150], size=(count, 4, 3))
    high = rng.uniform([0, 0, 120], [100, 100, 150], size=(count, 4, 3))
    base = np.linspace(20, 80, 4)[:, None] * np.ones(3)
    zigzag = base + rng.choice([-15.0, 15.0], size=(count, 4, 3)) * np.array([1.0, -1.0, 1.0])
    zigzag[..., 2] = rng.uniform(0, 150, size=(count, 4))
    return np.concatenate([anywhere, high, zigzag]).reshape(3 * count, 12)


def test_vectorized_fitness_agrees_with_the_scalar_oracle(paper_terrain):
    rng = np.random.default_rng(11)
    start, goal = (5.0, 5.0, 10.0), (95.0, 95.0, 10.0)
    fitness = PaperFitness(terrain=paper_terrain, start_m=start, goal_m=goal)
    X = _population(rng, 12)
    terms = fitness.terms(X)
    collided = 0
    sharp = 0
    for i, x in enumerate(X):
        expected = oracle_terms(x, start, goal, paper_terrain)
        got = terms.row(i)
        for name in TERMS:
            assert got[name] == pytest.approx(expected[name], rel=1e-9, abs=1e-9), (i, name)
        collided += expected["collision"] > 0
        sharp += expected["curvature"] > 1e4  # curvature above kappa_max somewhere
    # the sample really covers both sides of each branch
    assert 0 < collided < len(X)
    assert sharp > 0 and terms.climb.max() > 0
    np.testing.assert_allclose(fitness(X), oracle_population(X, start, goal, paper_terrain), rtol=1e-9)


def test_oracle_agreement_with_other_k_n_and_limits(paper_terrain):
    rng = np.random.default_rng(12)
    start, goal = (0.0, 50.0, 30.0), (100.0, 40.0, 90.0)
    basis = SplineBasis(inner_waypoints=6, samples=57)
    fitness = PaperFitness(paper_terrain, start, goal, basis=basis, kappa_max=0.05, theta_max_rad=math.radians(20))
    X = rng.uniform(0, 100, size=(8, 18))
    terms = fitness.terms(X)
    for i, x in enumerate(X):
        expected = oracle_terms(x, start, goal, paper_terrain, inner_waypoints=6, samples=57, kappa_max=0.05, theta_max_rad=math.radians(20))
        for name in TERMS:
            assert terms.row(i)[name] == pytest.approx(expected[name], rel=1e-9, abs=1e-9)


def test_path_through_a_peak_is_penalized_and_one_above_all_peaks_is_not(paper_terrain):
    def straight(z: float) -> PaperFitness:
        return PaperFitness(paper_terrain, (5.0, 5.0, z), (95.0, 95.0, z))

    inner = lambda z: np.array([[5 + 18 * j, 5 + 18 * j, z] for j in range(1, 5)]).ravel()  # noqa: E731
    low, high = straight(40.0), straight(140.0)
    assert paper_terrain.height(np.linspace(5, 95, 100), np.linspace(5, 95, 100)).max() > 40.0
    assert paper_terrain.max_height_m < 140.0
    t_low, t_high = low.terms(inner(40.0)), high.terms(inner(140.0))
    assert t_low.collision[0] == pytest.approx(1000.0 * (1.0 + t_low.length[0] / 1000.0))
    assert t_high.collision[0] == 0.0
    # straight and level: only the length remains
    assert t_high.total[0] == pytest.approx(math.hypot(90.0, 90.0), rel=1e-12)
    assert t_high.curvature[0] < 1e-12 and t_high.climb[0] == 0.0


# ---------------------------------------------------------------- the paper's ambiguities, by hand


def test_curvature_penalty_is_a_running_total_squared_over_interior_samples():
    # interior kappas 0.25, 1.0, 0.5 (kappa_max 0.5); the end samples are excluded, whatever they are
    kappa = np.array([99.0, 0.25, 1.0, 0.5, 99.0])
    # increments: 50 (0.25/0.5)^2 = 12.5 ; 1000 (1.0 - 0.5)^3 = 125 ; 50 (0.5/0.5)^2 = 50 (kappa == max is "<=")
    # running totals: 12.5, 137.5, 187.5 ; F = 12.5^2 + 137.5^2 + 187.5^2
    assert curvature_penalty(kappa, 0.5) == pytest.approx(12.5**2 + 137.5**2 + 187.5**2, rel=1e-15)
    # batch axis: one row per path
    rows = np.stack([kappa, np.zeros(5)])
    np.testing.assert_allclose(curvature_penalty(rows, 0.5), [54218.75, 0.0])
    assert PAPER_KAPPA_MAX == 0.5


def test_climb_penalty_per_segment_with_vertical_segments():
    steep = math.radians(75.0)
    points = np.array(
        [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, math.tan(steep)],  # climbs at 75 deg: (75 - 60 deg)^2
            [2.0, 0.0, math.tan(steep) + 1.0],  # 45 deg: within the limit, 0
            [2.0, 0.0, math.tan(steep) + 3.0],  # vertical (h = 0, dz != 0): 1000
            [2.0, 0.0, math.tan(steep) + 3.0],  # no motion at all: 0
            [3.0, 0.0, 3.0],  # descends at 75 deg: |dz| counts, (75 - 60 deg)^2
        ]
    )
    expected = 2 * (steep - math.pi / 3) ** 2 + 1000.0
    assert climb_penalty(points, PAPER_THETA_MAX_RAD) == pytest.approx(expected, rel=1e-12)
    # theta_max >= pi/2 switches the vertical penalty off (the paper's third condition)
    assert climb_penalty(points, math.pi / 2) == 0.0


def _climb_penalty_per_segment(points, theta_max_rad):
    # the paper's rule one segment at a time (module docstring of planners.fitness)
    total = 0.0
    for a, b in zip(points[:-1], points[1:]):
        h, dz = math.hypot(b[0] - a[0], b[1] - a[1]), abs(b[2] - a[2])
        if h == 0.0:
            total += 1000.0 if dz != 0.0 and theta_max_rad < math.pi / 2 else 0.0
        elif math.atan(dz / h) > theta_max_rad:
            total += (math.atan(dz / h) - theta_max_rad) ** 2
    return total


@pytest.mark.parametrize("theta_max_rad", [-0.3, 0.0, 0.1, math.pi / 3, 1.5])
def test_climb_penalty_is_the_per_segment_rule_for_any_limit(theta_max_rad):
    rng = np.random.default_rng(11)
    points = np.cumsum(rng.normal(0.0, 1.0, (40, 3)) * [1.0, 1.0, 2.0], axis=0)
    points[5] = points[4]  # a segment of no extent
    points[9, :2] = points[8, :2]  # a vertical one
    assert climb_penalty(points, theta_max_rad) == pytest.approx(_climb_penalty_per_segment(points, theta_max_rad), rel=1e-12)


def test_vertical_path_through_the_spline_hits_the_floating_point_edge_of_the_1000_case():
    # A path straight up: every segment is vertical in exact arithmetic. The spline's samples are
    # B @ controls, so x and y are 50 only up to rounding: segments whose horizontal extent is
    # exactly 0 get the paper's 1000, the others (h ~ 1e-14) a climb angle of ~pi/2 and so
    # (pi/2 - pi/3)^2. This documents the literal reading (h == 0 exactly) and its discontinuity.
    terrain = GaussianPeaksTerrain((100.0, 100.0), np.zeros((0, 5)))
    fitness = PaperFitness(terrain, (50.0, 50.0, 10.0), (50.0, 50.0, 110.0), basis=SplineBasis(4, 30))
    x = np.array([[50.0, 50.0, 10.0 + 20.0 * j] for j in range(1, 5)]).ravel()
    terms = fitness.terms(x)
    points = fitness.sample(x).points_m[0]
    delta = np.diff(points, axis=0)
    exact_vertical = int(np.sum(np.hypot(delta[:, 0], delta[:, 1]) == 0.0))
    near_vertical = 29 - exact_vertical
    assert terms.climb[0] == pytest.approx(1000.0 * exact_vertical + near_vertical * (math.pi / 2 - math.pi / 3) ** 2, rel=1e-9)
    assert terms.length[0] == pytest.approx(100.0)


def test_collision_is_tested_at_every_sample_including_the_ends_and_only_there():
    terrain = GaussianPeaksTerrain((100.0, 100.0), np.array([[10.0, 0.0, 50.0, 0.5, 0.5]]))  # a thin spike at x = 10
    length = np.array([20.0])
    on_samples = np.array([[[0.0, 0.0, 1.0], [10.0, 0.0, 1.0], [20.0, 0.0, 1.0]]])  # the middle sample hits it
    between = np.array([[[0.0, 0.0, 1.0], [5.0, 0.0, 1.0], [15.0, 0.0, 1.0], [20.0, 0.0, 1.0]]])  # steps over it
    assert collision_penalty(on_samples, terrain, length)[0] == pytest.approx(1000.0 * (1 + 20.0 / 1000.0))
    assert collision_penalty(between, terrain, length)[0] == 0.0
    # only the last sample (the goal) underground still counts, once
    goal_low = np.array([[[0.0, 50.0, 1.0], [10.0, 50.0, 1.0], [10.0, 0.0, 40.0]]])
    assert collision_penalty(goal_low, terrain, length)[0] == pytest.approx(1020.0)
    # exactly on the ground is not below it
    touching = np.array([[[10.0, 0.0, 50.0], [20.0, 0.0, 1.0]]])
    assert collision_penalty(touching, terrain, length)[0] == 0.0


# ------------------------------------------------------ the three readings of the curvature accumulation

# interior curvatures 0.25, 0.5, 1.0 (end samples ignored): increments 12.5, 50, 125
KAPPA = np.array([9.0, 0.25, 0.5, 1.0, 9.0])


@pytest.mark.parametrize(
    "reading, expected",
    [
        ("running_total_squared", 12.5**2 + 62.5**2 + 187.5**2),
        ("accumulated", 12.5 + 50.0 + 125.0),
        ("per_sample_squared", 12.5**2 + 50.0**2 + 125.0**2),
    ],
)
def test_each_reading_on_a_hand_computed_case(reading, expected):
    assert curvature_penalty(KAPPA, 0.5, reading) == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize("reading", CURVATURE_READINGS)
def test_vectorized_agrees_with_the_oracle_for_every_reading(reading):
    rng = np.random.default_rng(11)
    terrain = GaussianPeaksTerrain((100.0, 100.0), random_peaks(20, (20.0, 80.0), (6.0, 14.0), (100.0, 100.0), rng))
    start, goal = (5.0, 5.0, 10.0), (95.0, 95.0, 10.0)
    X = rng.uniform([0.0, 0.0, 0.0] * 4, [100.0, 100.0, 150.0] * 4, size=(25, 12))
    fitness = PaperFitness(terrain, start, goal, curvature_reading=reading)
    terms = fitness.terms(X)
    for i, x in enumerate(X):
        oracle = oracle_terms(x, start, goal, terrain, curvature_reading=reading)
        for key, value in terms.row(i).items():
            assert value == pytest.approx(oracle[key], rel=1e-9, abs=1e-12)


def test_unknown_reading_is_rejected():
    terrain = GaussianPeaksTerrain((100.0, 100.0), np.empty((0, 5)))
    with pytest.raises(ValueError, match="curvature reading"):
        PaperFitness(terrain, (0.0, 0.0, 1.0), (1.0, 1.0, 1.0), curvature_reading="squares")


# ------------------------------------------------------------------------------- bitwise pieces


def test_fitness_curvature_squared_is_bitwise_the_geometry_function():
    from planners.fitness import _curvature_squared
    from planners.geometry import curvature_squared_components

    rng = np.random.default_rng(11)
    v, a = rng.normal(size=(3, 7, 40)) * 10.0 ** rng.uniform(-3, 3, (3, 7, 40)), rng.normal(size=(3, 7, 40))
    expected = curvature_squared_components(*v, *a)
    assert np.array_equal(_curvature_squared(v.copy(), a.copy()), expected)
    v[:, 2, 5] = 0.0  # a cusp: infinite curvature
    v[1, 4, 9] = np.nan
    with np.errstate(invalid="ignore"):
        expected = curvature_squared_components(*v, *a)
        assert np.isinf(expected[2, 5]) and not np.isfinite(expected[4, 9])
        assert np.array_equal(_curvature_squared(v, a), expected, equal_nan=True)
