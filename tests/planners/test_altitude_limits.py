"""planners.altitude_limits and the aircraft fitness judging each sample by the limit at its altitude."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.altitude_limits import AltitudeLimits
from planners.fitness_aircraft import AircraftFitness
from planners.path import SplineBasis
from planners.terrain import GaussianPeaksTerrain

TABLE = AltitudeLimits(
    altitude_m=np.array([0.0, 1000.0, 3000.0]),
    max_curvature_per_m=np.array([0.01, 0.008, 0.005]),
    max_climb_rad=np.radians([9.0, 7.0, 4.0]),
    max_descent_rad=np.radians([8.0, 7.0, 6.0]),
)


def test_linear_between_levels_and_clamped_outside():
    z = np.array([-500.0, 0.0, 500.0, 2000.0, 3000.0, 9000.0])
    assert np.allclose(TABLE.at("max_climb_rad", z), np.radians([9.0, 9.0, 8.0, 5.5, 4.0, 4.0]))
    assert TABLE.at("max_curvature_per_m", np.ones((2, 3)) * 1000.0).shape == (2, 3)
    constant = TABLE.with_constant("max_climb_rad", 0.1)
    assert np.all(constant.at("max_climb_rad", z) == 0.1)
    assert np.array_equal(constant.max_descent_rad, TABLE.max_descent_rad)


@pytest.mark.parametrize("bad", [
    {"altitude_m": np.array([0.0, 0.0, 1.0])},
    {"altitude_m": np.array([1000.0, 0.0, 3000.0])},
    {"max_climb_rad": np.array([0.1, -0.1, 0.1])},
    {"max_descent_rad": np.array([0.1, 0.1])},
])
def test_bad_tables_are_refused(bad):
    fields = {name: getattr(TABLE, name) for name in ("altitude_m", "max_curvature_per_m", "max_climb_rad", "max_descent_rad")}
    with pytest.raises(ValueError):
        AltitudeLimits(**(fields | bad))


def _climbing_fitness(base_m: float, table):
    """A straight 6-degree climb of 400 m horizontally, starting at ``base_m`` over flat ground."""
    terrain = GaussianPeaksTerrain(size_m=(2000.0, 2000.0), peaks=np.zeros((0, 5)))
    rise = 400.0 * math.tan(math.radians(6.0))
    start, goal = (100.0, 100.0, base_m), (500.0, 100.0, base_m + rise)
    basis = SplineBasis(2, 40)
    fitness = AircraftFitness(terrain, start, goal, basis, max_curvature_per_m=0.01, max_climb_rad=math.radians(9.0),
                              max_descent_rad=math.radians(8.0), planning_margin=1.0, altitude_limits=table)
    straight = np.array([[100.0 + 400.0 * f, 100.0, base_m + rise * f] for f in (1 / 3, 2 / 3)]).ravel()[None, :]
    return fitness.terms(straight)


def test_a_climb_feasible_low_is_infeasible_high():
    low, high = _climbing_fitness(100.0, TABLE), _climbing_fitness(2800.0, TABLE)
    assert low.climb[0] == 0.0  # 6 deg below the 8.9 deg limit at 100 m
    assert high.climb[0] > 10.0  # above the ~4.3 deg limit near 2.8 km: the violation bracket of C = 10
    assert _climbing_fitness(2800.0, None).climb[0] == 0.0  # one limit for all altitudes: judged by 9 deg
