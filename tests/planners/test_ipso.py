"""IPSO mechanisms: the paper's schedules, the permuted Halton digits, terrain-aware heights, elites."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import qmc

from planners import ipso
from planners.fitness import PaperFitness
from planners.halton import digits, permuted_halton, radical_inverse_permuted, terrain_aware_halton, terrain_safe_heights
from planners.optimizer import Bounds, make_optimizer
from planners.path import SplineBasis
from planners.terrain import GaussianPeaksTerrain

T = 100


def sig(z):
    return 1.0 / (1.0 + math.exp(-z))


@pytest.mark.parametrize("t", [0, T / 2, T])
def test_schedules_match_the_paper_at_0_half_and_end(t):
    # the paper's formulas written out with its T_max = 100
    assert ipso.c1(t, T) == pytest.approx(0.8 + 1.7 / (1 + math.exp((t - 50) / 10)))
    assert ipso.c2(t, T) == pytest.approx(0.8 + 1.7 / (1 + math.exp(-(t - 50) / 10)))
    assert ipso.b_t(t, T) == pytest.approx(1 + 1.5 / (1 + math.exp((t - 50) / 10)))
    assert ipso.c3(t, T) == pytest.approx(1 - t / T)
    assert ipso.r_theta(t, T) == pytest.approx(2 * math.exp(-t / T))
    assert ipso.theta(t, T) == pytest.approx(2 * math.pi * t / T)
    assert ipso.delta(t, T) == pytest.approx(0.5 + 0.5 * (1 - t / T))
    alpha, A, w1 = 10.0, 0.05, math.pi / 10
    expected = 0.9 - 0.5 * sig(alpha * (t / T - 0.5)) + A * math.sin(w1 * t)
    assert ipso.omega(t, T) == pytest.approx(expected)


def test_schedule_end_values_and_time_scaling():
    assert ipso.c1(T / 2, T) == pytest.approx(1.65) and ipso.c2(T / 2, T) == pytest.approx(1.65)
    assert ipso.c1(0, T) > 2.48 and ipso.c1(T, T) < 0.82
    assert ipso.omega(0, T) == pytest.approx(0.9 - 0.5 * sig(-5), abs=1e-12)
    assert ipso.omega(T / 2, T) == pytest.approx(0.65)
    assert ipso.omega(17, T) == pytest.approx(0.9 - 0.5 * sig(10 * (0.17 - 0.5)) + 0.05 * math.sin(math.pi / 10 * 17))
    # other run lengths: evaluated at tau = 100 t / T_max
    assert ipso.c1(25, 50) == pytest.approx(ipso.c1(50, 100))
    assert ipso.b_t(400, 400) == pytest.approx(ipso.b_t(100, 100))


def test_logistic_variate_is_the_papers_formula():
    rng_a, rng_b = np.random.default_rng(3), np.random.default_rng(3)
    L = ipso.logistic_variate(2.0, (1000,), rng_a)
    u = rng_b.random(1000)
    np.testing.assert_allclose(L, 2.0 * np.log(1.0 / u - 1.0))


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


def test_elites_survive_replacement_unchanged():
    rng = np.random.default_rng(4)
    X, f = rng.random((50, 12)), rng.random(50)
    new, mask = ipso.replace_non_elites(X, f, rng.random((50, 12)) + 5.0, 0.2)
    assert mask.sum() == 10
    assert set(np.flatnonzero(mask)) == set(np.argsort(f)[:10])
    np.testing.assert_array_equal(new[mask], X[mask])
    assert np.all(new[~mask] >= 5.0)


def _problem():
    terrain = GaussianPeaksTerrain((100.0, 100.0), [[50, 50, 60, 15, 15], [30, 70, 40, 10, 12]])
    fitness = PaperFitness(terrain, (5.0, 5.0, 10.0), (95.0, 95.0, 10.0), SplineBasis(4, 100))
    return fitness, Bounds(np.tile([0, 0, 0.0], 4), np.tile([100, 100, 150.0], 4))


@pytest.mark.parametrize("response", ["perturb", "reinit"])
def test_stagnation_response_keeps_elites_and_counts_evaluations(response):
    fitness, bounds = _problem()
    optimizer = make_optimizer("ipso", {"stagnation_response": response, "iterations": 40})
    calls = []

    def recorder(X):
        calls.append(np.array(X))
        return fitness(X)

    result = optimizer.minimize(recorder, bounds, rng=np.random.default_rng(1))
    assert result.evaluations == sum(len(c) for c in calls)
    responses = int(result.message.split()[0])
    assert responses >= 1  # 40 iterations of a 2-peak problem stagnate at least once
    assert result.evaluations == 50 + 40 * 50 + responses * 40  # 80 % of 50 re-evaluated per response
    # every response batch holds 40 rows (the non-elites)
    assert sum(1 for c in calls if len(c) == 40) == responses


def test_mechanism_switches_change_the_run():
    fitness, bounds = _problem()
    base = make_optimizer("ipso", {"iterations": 10}).minimize(fitness, bounds, rng=np.random.default_rng(2))
    for switch in ("halton_init", "adaptive_parameters", "spiral", "previous_position_term", "laplace"):
        other = make_optimizer("ipso", {"iterations": 10, switch: False}).minimize(fitness, bounds, rng=np.random.default_rng(2))
        assert not np.array_equal(other.best_x, base.best_x), switch


def test_frozen_parameters_when_adaptation_is_off():
    frozen = make_optimizer("ipso", {"adaptive_parameters": False})
    for t in (1, 30, 100):
        assert frozen.parameters(t, 100) == pytest.approx((0.65, 1.65, 1.65))
