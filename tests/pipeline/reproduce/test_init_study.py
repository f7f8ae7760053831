"""Initialization-study metrics and generators."""

import numpy as np
import pytest

from pipeline.reproduce.init_study import (
    InitProblem,
    centered_discrepancy,
    generate,
    improvement_pct,
    logistic_unit,
    measure,
    occupied_fraction,
    run_init_study,
    scale_to_unit,
)
from planners.optimizer import Bounds
from planners.terrain import GaussianPeaksTerrain


def test_coverage_counts_exactly_on_a_constructed_set():
    # 4 x 4 grid: points in cells (0,0), (0,0) again, (3,3) (on the upper face), (1,2)
    points = np.array([[0.1, 0.1], [0.2, 0.05], [1.0, 1.0], [0.3, 0.6]])
    assert occupied_fraction(points, 4) == 3 / 16
    assert occupied_fraction(points, 1) == 1.0


def test_a_centred_grid_is_more_uniform_than_random_points():
    g = (np.arange(8) + 0.5) / 8
    grid = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    random = np.random.default_rng(0).random((64, 2))
    assert centered_discrepancy(grid) < 0.5 * centered_discrepancy(random)
    assert occupied_fraction(grid, 8) == 1.0 > occupied_fraction(random, 8)


def test_logistic_map_iterates_from_its_seed():
    rows = logistic_unit(3, 2, np.random.default_rng(1))
    z0 = np.random.default_rng(1).uniform(0, 1, 2)
    z1 = 4 * z0 * (1 - z0)
    np.testing.assert_allclose(rows[0], z1)
    np.testing.assert_allclose(rows[1], 4 * z1 * (1 - z1))


def test_scale_to_unit_and_improvement_definitions():
    np.testing.assert_allclose(scale_to_unit([[5.0, 150.0]], [0, 100], [10, 200]), [[0.5, 0.5]])
    assert improvement_pct("cd_full", 0.5, 1.0) == 50.0  # discrepancy halved
    assert improvement_pct("coverage_xy", 0.6, 0.4) == pytest.approx(50.0)  # coverage up by half


def _problem():
    terrain = GaussianPeaksTerrain((100.0, 100.0), np.array([[50.0, 50.0, 80.0, 15.0, 15.0]]))
    bounds = Bounds(np.tile([0.0, 0.0, 0.0], 4), np.tile([100.0, 100.0, 150.0], 4))
    return InitProblem(bounds, terrain, particles=50, alpha=0.1)


def test_terrain_aware_halton_only_lifts_heights():
    problem = _problem()
    plain = generate("permuted-halton", problem, np.random.default_rng(4))
    lifted = generate("permuted-halton-terrain", problem, np.random.default_rng(4))
    w_plain, w_lifted = plain.reshape(50, 4, 3), lifted.reshape(50, 4, 3)
    np.testing.assert_array_equal(w_plain[..., :2], w_lifted[..., :2])
    assert np.all(w_lifted[..., 2] >= w_plain[..., 2])
    ground = problem.terrain.height(w_lifted[..., 0], w_lifted[..., 1])
    assert np.all(w_lifted[..., 2] >= np.minimum(ground + 8.0, 150.0) - 1e-9)


def test_study_reports_logistic_as_zero_baseline_and_halton_beats_it():
    result = run_init_study(_problem(), replicates=20, root_seed=1)
    rows = {row.method: row for row in result.rows}
    assert all(v == 0.0 for v in rows["logistic"].improvement_pct.values())
    assert rows["scipy-halton"].improvement_pct["cd_xy"] > 0
    assert rows["permuted-halton"].mean["cd_xy"] < rows["uniform"].mean["cd_xy"]
    metrics = measure(scale_to_unit(generate("uniform", _problem(), np.random.default_rng(0)), *_bounds()))
    assert 0 < metrics.coverage_xy <= 1


def _bounds():
    b = _problem().bounds
    return b.lower, b.upper
