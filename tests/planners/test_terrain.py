"""Terrains (planners/terrain.py): the paper's Gaussian peaks, bilinear grids, and the vectorized below-ground test."""

from __future__ import annotations

import math

import numpy as np

from planners.terrain import GaussianPeaksTerrain, GridTerrain, random_peaks


def paper_height(x: float, y: float, peaks) -> float:
    """The IPSO paper's Eq. of §1.1, written out independently: sum h exp(-((x-xi)/xs)^2 - ((y-yi)/ys)^2)."""
    total = 0.0
    for xi, yi, hi, xsi, ysi in peaks:
        total += hi * math.exp(-(((x - xi) / xsi) ** 2) - ((y - yi) / ysi) ** 2)
    return total


def test_gaussian_matches_paper_formula_at_random_points():
    rng = np.random.default_rng(1)
    peaks = random_peaks(20, (20.0, 80.0), (6.0, 14.0), (100.0, 100.0), rng)
    terrain = GaussianPeaksTerrain(size_m=(100.0, 100.0), peaks=peaks)
    x, y = rng.uniform(-10, 110, 300), rng.uniform(-10, 110, 300)
    expected = [paper_height(a, b, peaks) for a, b in zip(x, y)]
    np.testing.assert_allclose(terrain.height(x, y), expected, rtol=1e-12, atol=1e-12)
    # any input shape, output has the broadcast shape
    assert terrain.height(x.reshape(3, 100), y.reshape(3, 100)).shape == (3, 100)
    assert np.ndim(terrain.height(1.0, 2.0)) == 0


def test_gaussian_max_height_bounds_every_sample_and_is_attained():
    rng = np.random.default_rng(2)
    terrain = GaussianPeaksTerrain((100.0, 100.0), random_peaks(20, (20.0, 80.0), (6.0, 14.0), (100.0, 100.0), rng))
    xx, yy = np.meshgrid(np.linspace(0, 100, 401), np.linspace(0, 100, 401))
    sampled = terrain.height(xx, yy).max()
    assert terrain.max_height_m >= sampled - 1e-9
    assert terrain.max_height_m <= sampled + 0.5  # a 0.25 m grid misses the true top by very little
    assert terrain.x_bounds_m == (0.0, 100.0) and terrain.y_bounds_m == (0.0, 100.0)


def test_random_peaks_in_ranges_and_reproducible():
    draw = lambda seed: random_peaks(50, (10.0, 30.0), (2.0, 5.0), (200.0, 100.0), np.random.default_rng(seed))  # noqa: E731
    peaks = draw(3)
    assert peaks.shape == (50, 5)
    assert np.all((peaks[:, 0] >= 0) & (peaks[:, 0] <= 200) & (peaks[:, 1] >= 0) & (peaks[:, 1] <= 100))
    assert np.all((peaks[:, 2] >= 10) & (peaks[:, 2] <= 30))
    assert np.all((peaks[:, 3:] >= 2) & (peaks[:, 3:] <= 5))
    np.testing.assert_array_equal(peaks, draw(3))
    assert not np.array_equal(peaks, draw(4))


def _random_grid(rng, nx=7, ny=5):
    x = np.cumsum(rng.uniform(5, 15, nx)) - 5
    y = np.cumsum(rng.uniform(5, 15, ny)) - 5
    z = rng.uniform(0, 100, (ny, nx))
    return GridTerrain(x_m=x, y_m=y, z_m=z)


def test_bilinear_exact_at_grid_nodes():
    grid = _random_grid(np.random.default_rng(4))
    xx, yy = np.meshgrid(grid.x_m, grid.y_m)
    np.testing.assert_array_equal(grid.height(xx, yy), grid.z_m)


def test_bilinear_reproduces_a_plane_exactly():
    rng = np.random.default_rng(5)
    x, y = np.array([0.0, 3.0, 10.0, 11.0, 30.0]), np.array([0.0, 7.0, 8.0, 20.0])
    plane = lambda a, b: 12.0 + 0.7 * a - 1.3 * b  # noqa: E731
    xx, yy = np.meshgrid(x, y)
    grid = GridTerrain(x_m=x, y_m=y, z_m=plane(xx, yy))
    qx, qy = rng.uniform(0, 30, 500), rng.uniform(0, 20, 500)
    np.testing.assert_allclose(grid.height(qx, qy), plane(qx, qy), rtol=0, atol=1e-10)


def test_bilinear_continuous_across_cell_edges_and_clamped_outside():
    grid = _random_grid(np.random.default_rng(6))
    steepest = np.abs(np.diff(grid.z_m, axis=1) / np.diff(grid.x_m)).max() + np.abs(np.diff(grid.z_m, axis=0).T / np.diff(grid.y_m)).max()
    eps = 1e-7
    for xe in grid.x_m[1:-1]:  # across every interior vertical cell edge, at random y
        y = np.random.default_rng(7).uniform(grid.y_m[0], grid.y_m[-1], 20)
        jump = np.abs(grid.height(xe + eps, y) - grid.height(xe - eps, y))
        assert np.all(jump <= 2 * eps * steepest + 1e-12)
    for ye in grid.y_m[1:-1]:
        x = np.random.default_rng(8).uniform(grid.x_m[0], grid.x_m[-1], 20)
        jump = np.abs(grid.height(x, ye + eps) - grid.height(x, ye - eps))
        assert np.all(jump <= 2 * eps * steepest + 1e-12)
    # outside the grid: the nearest edge value
    assert grid.height(grid.x_m[0] - 50, grid.y_m[0] - 50) == grid.z_m[0, 0]
    assert grid.height(grid.x_m[-1] + 50, grid.y_m[-1] + 50) == grid.z_m[-1, -1]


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
