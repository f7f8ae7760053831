"""planners/clearance.py: the least clearance of polyline segments against a dense independent sampling."""

from __future__ import annotations

import numpy as np
import pytest

from planners.clearance import PEAKS_TOLERANCE_M, polyline_clearance_m, segment_min_clearance_m
from planners.terrain import GaussianPeaksTerrain, GridTerrain


def dense_min(points: np.ndarray, terrain, per_segment: int = 20_000) -> np.ndarray:
    t = np.linspace(0.0, 1.0, per_segment)[:, None]
    out = []
    for a, b in zip(points[:-1], points[1:]):
        p = a + t * (b - a)
        out.append(np.min(p[:, 2] - terrain.height(p[:, 0], p[:, 1])))
    return np.array(out)


def rough_grid(rng) -> GridTerrain:
    x = np.cumsum(rng.uniform(40.0, 120.0, 30))
    y = np.cumsum(rng.uniform(40.0, 120.0, 25))
    return GridTerrain(x_m=x - x[0], y_m=y - y[0], z_m=rng.uniform(0.0, 300.0, (25, 30)))


def random_polyline(rng, terrain, n: int = 40) -> np.ndarray:
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    xy = rng.uniform([x0 - 50, y0 - 50], [x1 + 50, y1 + 50], (n, 2))
    z = rng.uniform(0.0, 400.0, n)
    return np.column_stack([xy, z])


@pytest.mark.parametrize("seed", range(4))
def test_grid_segments_are_exact(seed):
    rng = np.random.default_rng(seed)
    terrain = rough_grid(rng)
    points = random_polyline(rng, terrain)
    exact = segment_min_clearance_m(points, terrain)
    dense = dense_min(points, terrain)
    assert np.all(exact <= dense + 1e-9)  # never above what any sample of the segment shows
    # and the dense sampling finds it, to its resolution: the steepest slope times its step
    step_m = np.hypot(*np.diff(points[:, :2], axis=0).T) / 20_000
    slope = np.abs(np.diff(terrain.z_m, axis=0)).max() / np.diff(terrain.y_m).min() + np.abs(np.diff(terrain.z_m, axis=1)).max() / np.diff(terrain.x_m).min()
    assert np.all(dense - exact <= (slope + 1.0) * step_m)


@pytest.mark.parametrize("seed", range(4))
def test_peaks_segments_are_a_tight_lower_bound(seed):
    rng = np.random.default_rng(seed)
    peaks = np.column_stack([rng.uniform(0, 3000, 12), rng.uniform(0, 2000, 12), rng.uniform(-100, 600, 12),
                             rng.uniform(30, 400, 12), rng.uniform(30, 400, 12)])
    terrain = GaussianPeaksTerrain((3000.0, 2000.0), peaks)
    points = random_polyline(rng, terrain)
    bound = segment_min_clearance_m(points, terrain)
    dense = dense_min(points, terrain)
    assert np.all(bound <= dense + 1e-9)
    assert np.all(bound >= dense - PEAKS_TOLERANCE_M - 1e-6)


def test_a_ridge_between_two_samples_is_seen():
    # two samples 300 m apart either side of a 500 m wall 90 m thick: both clear it by far, the segment runs through it
    terrain = GaussianPeaksTerrain((3000.0, 2000.0), np.array([[1500.0, 1000.0, 500.0, 45.0, 2000.0]]))
    points = np.array([[1350.0, 1000.0, 200.0], [1650.0, 1000.0, 200.0]])
    assert np.all(points[:, 2] - terrain.height(points[:, 0], points[:, 1]) > 199.0)
    assert segment_min_clearance_m(points, terrain)[0] == pytest.approx(200.0 - 500.0, abs=PEAKS_TOLERANCE_M)
    grid_x, grid_y = np.linspace(0, 3000, 301), np.linspace(0, 2000, 201)
    grid = GridTerrain(grid_x, grid_y, terrain.height(*np.meshgrid(grid_x, grid_y)))
    assert segment_min_clearance_m(points, grid)[0] == pytest.approx(-300.0, abs=1e-6)


def test_polyline_clearance_is_each_sample_and_its_segments():
    terrain = GaussianPeaksTerrain((3000.0, 2000.0), np.array([[1500.0, 1000.0, 500.0, 45.0, 2000.0]]))
    points = np.array([[1000.0, 1000.0, 100.0], [1350.0, 1000.0, 200.0], [1650.0, 1000.0, 200.0], [2000.0, 1000.0, 100.0]])
    series = polyline_clearance_m(points, terrain)
    assert series.shape == (4,)
    assert series[0] == pytest.approx(100.0, abs=1e-3)  # its segment clears the ground by more
    assert series[1] == pytest.approx(-300.0, abs=0.1) and series[2] == pytest.approx(-300.0, abs=0.1)
    batch = polyline_clearance_m(np.stack([points, points + [0.0, 0.0, 1000.0]]), terrain)
    assert batch.shape == (2, 4) and np.allclose(batch[0], series) and np.allclose(batch[1], series + 1000.0, atol=0.1)


def test_other_terrains_are_sampled():
    class Slope:
        def height(self, x, y):
            return 0.1 * np.asarray(x, float) + 0.0 * np.asarray(y, float)

    points = np.array([[0.0, 0.0, 50.0], [1000.0, 0.0, 50.0]])
    assert segment_min_clearance_m(points, Slope())[0] == pytest.approx(-50.0)
