"""The vectorized IPSO pieces agree bitwise with plain per-index / per-term formulas of the paper (§2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.halton import digits, first_primes, permuted_halton


def _reference_radical_inverse(n: int, base: int, sigma) -> float:
    # the paper's finite sum, one index at a time, places added in order
    total, scale = 0.0, 1.0 / base
    for a_k in digits(n, base):
        total += sigma[a_k] * scale
        scale /= base
    return total


def test_vectorized_permuted_halton_is_bitwise_the_per_index_digit_sum():
    start, count, dimension = 7, 130, 14  # indices across several digit counts; bases up to 43
    P = permuted_halton(count, dimension, np.random.default_rng(21), start=start)
    rng = np.random.default_rng(21)
    sigmas = [rng.permutation(int(b)) for b in first_primes(dimension)]
    expected = [[_reference_radical_inverse(n, int(b), s) for b, s in zip(first_primes(dimension), sigmas)] for n in range(start, start + count)]
    assert np.array_equal(P, np.array(expected))


def _near_surface_points(terrain, rng, rows=60, n=90):
    # points across and beyond the map (spline overshoot), many within 1e-8 .. 1 m of the ground
    # (closer than ~1e-11 m, height() itself rounds differently for different batch sizes)
    sx, sy = terrain.size_m
    x = rng.uniform(-0.8 * sx, 1.8 * sx, (rows, n))
    y = rng.uniform(-0.8 * sy, 1.8 * sy, (rows, n))
    ground = terrain.height(x, y)
    offset = rng.choice([-1.0, 1.0], (rows, n)) * 10.0 ** rng.uniform(-8, 0, (rows, n))
    z = np.where(rng.random((rows, n)) < 0.7, ground + offset, rng.uniform(-20, 200, (rows, n)))
    z[::3] += 1000.0  # some rows clear of everything
    x[0, 3], y[1, 5], z[2, 7] = np.nan, np.inf, np.nan
    return x, y, z


def test_any_below_is_the_exact_height_comparison():
    from planners.terrain import GaussianPeaksTerrain, random_peaks

    rng = np.random.default_rng(4)
    for size_m, heights_m in (((100.0, 100.0), (20.0, 80.0)), ((3000.0, 1000.0), (-50.0, 300.0))):
        terrain = GaussianPeaksTerrain(size_m, random_peaks(15, heights_m, (0.05 * size_m[0], 0.15 * size_m[0]), size_m, rng))
        with np.errstate(invalid="ignore"):  # the NaN and inf coordinates
            x, y, z = _near_surface_points(terrain, rng)
            expected = np.any(z < terrain.height(x, y), axis=-1)
            assert 0 < expected.sum() < expected.size
            assert np.array_equal(terrain.any_below(x, y, z), expected)
            assert np.array_equal(terrain.any_below(x[0], y[0], z[0]), expected[0])
        assert terrain.any_below(np.zeros((0, 5)), np.zeros((0, 5)), np.zeros((0, 5))).shape == (0,)
        assert terrain.any_below(np.zeros((3, 0)), np.zeros((3, 0)), np.zeros((3, 0))).tolist() == [False] * 3


def test_empty_inputs_give_empty_results():
    from planners.fitness import PaperFitness
    from planners.halton import radical_inverse_permuted
    from planners.terrain import GaussianPeaksTerrain

    terrain = GaussianPeaksTerrain((100.0, 100.0), np.array([[50.0, 50.0, 30.0, 10.0, 10.0]]))
    fitness = PaperFitness(terrain, (5.0, 5.0, 10.0), (95.0, 95.0, 10.0))
    assert fitness(np.zeros((0, fitness.dimension))).shape == (0,)
    assert radical_inverse_permuted(np.array([], dtype=np.int64), 3, np.array([0, 2, 1])).shape == (0,)
    assert permuted_halton(0, 4, np.random.default_rng(0)).shape == (0, 4)
    with pytest.raises(ValueError, match="count"):
        permuted_halton(-1, 4, np.random.default_rng(0))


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


def _velocity_as_written(ipso, X, V, X_last, pbest, g, t, t_max, rng):
    # §2.3's update exactly as the paper writes it, one expression (the reference for the in-place code)
    from planners.ipso import _row_norms, c3, r_theta, theta

    s = ipso.settings
    w, k1, k2 = ipso.parameters(t, t_max)
    r1, r2 = rng.random(X.shape), rng.random(X.shape)
    if not s.spiral:
        return w * V + k1 * r1 * (pbest - X) + k2 * r2 * (g - X)
    to_best = g - X
    direction = rng.standard_normal(X.shape)
    direction = direction / np.maximum(_row_norms(direction), 1e-300)
    D = direction * _row_norms(to_best)
    rand3 = rng.random((X.shape[0], 1))
    angle = theta(t, t_max)
    S = c3(t, t_max, c3_initial=s.c3_initial) * rand3 * r_theta(t, t_max, a=s.spiral_a, b=s.spiral_b) * (
        math.cos(angle) * to_best + math.sin(angle) * D)
    if s.previous_position_term:
        return w * V + k1 * r1 * (pbest - 2.0 * X + X_last) + k2 * r2 * (g - 2.0 * X + X_last) + S
    return w * V + k1 * r1 * (pbest - X) + k2 * r2 * (g - X) + S


@pytest.mark.parametrize("switches", [{}, {"previous_position_term": False}, {"spiral": False}])
def test_in_place_velocity_and_move_are_bitwise_the_written_formulas(switches):
    from planners.ipso import IPSO, IPSOSettings, b_t, delta

    ipso = IPSO(IPSOSettings(**switches))
    data = np.random.default_rng(5)
    X, V, X_last, pbest = (data.normal(0.0, 30.0, (50, 12)) for _ in range(4))
    g = data.normal(0.0, 30.0, 12)
    for t in (1, 37, 100):
        originals = [a.copy() for a in (X, V, X_last, pbest, g)]
        fast = ipso._velocity(X, V, X_last, pbest, g, t, 100, np.random.default_rng(t))
        assert all(np.array_equal(a, b) for a, b in zip(originals, (X, V, X_last, pbest, g)))  # inputs untouched
        assert np.array_equal(fast, _velocity_as_written(ipso, X, V, X_last, pbest, g, t, 100, np.random.default_rng(t)))
        scale = float(b_t(t, 100))
        u = np.clip(np.random.default_rng(t).random(X.shape), 1e-12, 1.0 - 1e-12)
        written = X + scale * V + scale * np.log(1.0 / u - 1.0) * delta(t, 100) * 0.7
        assert np.array_equal(ipso._move(X, V, t, 100, 0.7, np.random.default_rng(t)), written)


def test_clips_are_np_clip():
    from planners.optimizer import Bounds, clip_in_place

    X = np.random.default_rng(2).normal(0.0, 2.0, (40, 6))
    X[3, 2], X[5, 0] = np.nan, np.inf
    bounds = Bounds(np.full(6, -1.0), np.full(6, 1.5))
    with np.errstate(invalid="ignore"):
        assert np.array_equal(bounds.clip(X), np.clip(X, -1.0, 1.5), equal_nan=True)
        assert np.array_equal(clip_in_place(X.copy(), -0.5, 0.5), np.clip(X, -0.5, 0.5), equal_nan=True)
