"""The three selectable readings of the paper's curvature accumulation (planners/fitness.py)."""

import numpy as np
import pytest

from planners.fitness import CURVATURE_READINGS, PaperFitness, curvature_penalty
from planners.fitness_oracle import oracle_terms
from planners.terrain import GaussianPeaksTerrain, random_peaks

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
