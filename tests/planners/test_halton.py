"""Permuted Halton sequences (planners/halton.py): the paper's digit sums by hand and bitwise against the
vectorized code, the plain Halton sequence as a special case, and the terrain-aware initial swarm (§2)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import qmc

from planners.halton import digits, first_primes, permuted_halton, radical_inverse_permuted, terrain_aware_halton, terrain_safe_heights
from planners.optimizer import Bounds
from planners.terrain import GaussianPeaksTerrain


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


def test_digits_and_hand_computed_permuted_radical_inverse():
    assert digits(9, 3) == [0, 0, 1] and digits(5, 3) == [2, 1] and digits(1, 2) == [1]
    sigma2 = np.array([1, 0])
    # n = 1 -> (1)_2: sigma(1)/2 = 0 ; n = 2 -> (0, 1): 1/2 + 0 ; n = 4 -> (0, 0, 1): 1/2 + 1/4 + 0
    np.testing.assert_allclose(radical_inverse_permuted([1, 2, 3, 4], 2, sigma2), [0.0, 0.5, 0.0, 0.75])
    sigma3 = np.array([2, 0, 1])
    # n = 5 = (2, 1)_3: sigma(2)/3 + sigma(1)/9 = 1/3 ; n = 9 = (0, 0, 1)_3: 2/3 + 2/9 + 0/27
    np.testing.assert_allclose(radical_inverse_permuted([5, 9], 3, sigma3), [1 / 3, 2 / 3 + 2 / 9])


def test_identity_permutation_is_the_plain_halton_sequence():
    plain = qmc.Halton(d=5, scramble=False).random(41)[1:]  # scipy starts at n = 0
    ours = np.stack([radical_inverse_permuted(np.arange(1, 41), b, np.arange(b)) for b in (2, 3, 5, 7, 11)], axis=1)
    np.testing.assert_allclose(ours, plain, atol=1e-12)


def test_permuted_halton_uses_one_permutation_per_dimension_from_rng():
    P = permuted_halton(20, 4, np.random.default_rng(8))
    assert P.shape == (20, 4) and np.all((P >= 0) & (P < 1))
    rng = np.random.default_rng(8)
    perms = [rng.permutation(b) for b in (2, 3, 5, 7)]
    np.testing.assert_allclose(P[:, 2], radical_inverse_permuted(np.arange(1, 21), 5, perms[2]))
    assert not np.allclose(P, permuted_halton(20, 4, np.random.default_rng(9)))


def test_terrain_safe_heights():
    terrain = GaussianPeaksTerrain((100.0, 100.0), [[50, 50, 80, 10, 10]])
    X = np.array([[50.0, 50.0, 5.0, 0.0, 0.0, 30.0, 50.0, 50.0, 149.0]])  # under the peak, flat, high
    safe = terrain_safe_heights(X, terrain, alpha=0.1, z_ceiling_m=150.0)
    ground = terrain.height(np.array([50.0, 0.0, 50.0]), np.array([50.0, 0.0, 50.0]))
    h_safe = 0.1 * terrain.max_height_m
    np.testing.assert_allclose(safe[0, 2::3], np.maximum(X[0, 2::3], ground + h_safe))
    np.testing.assert_allclose(safe[0, 0::3], X[0, 0::3])  # x, y untouched
    capped = terrain_safe_heights(X, terrain, alpha=0.9, z_ceiling_m=100.0)
    assert capped[0, 2] == 100.0  # never above the ceiling
    bounds = Bounds(np.tile([0, 0, 0.0], 3), np.tile([100, 100, 150.0], 3))
    swarm = terrain_aware_halton(50, bounds, terrain, np.random.default_rng(0), alpha=0.1)
    w = swarm.reshape(50, 3, 3)
    assert np.all(w[..., 2] >= terrain.height(w[..., 0], w[..., 1]) + h_safe - 1e-9)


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
