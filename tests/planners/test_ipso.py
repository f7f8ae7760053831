"""IPSO (planners/ipso.py): the paper's schedules, the logistic variate, elites, the stagnation response, the
mechanism switches, and the in-place velocity and move bitwise against the formulas as the paper writes them (§2.3)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners import ipso
from planners.fitness import PaperFitness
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
