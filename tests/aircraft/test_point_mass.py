"""The point-mass plant (aircraft/point_mass.py): the textbook turn radius, RK4 against fine Euler, wind, a terrain
strike, and ``advance`` flying the same flight as single steps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aircraft.point_mass import InnerLoopLags, PointMassPlant, point_mass_derivative, rk4_step
from aircraft.types import Command, InitialCondition, Termination
from tests.helpers.plants import Hill, state_row
from tests.helpers.tracking import LAGS


# -- plant ----------------------------------------------------------------------------------
def test_plant_holds_a_coordinated_turn_at_the_textbook_radius():
    bank = math.radians(20.0)
    plant = PointMassPlant(LAGS)
    plant.reset(InitialCondition((0.0, 0.0, 500.0), 0.0, 0.0, 50.0))
    xs = []
    for _ in range(int(120 * 120)):
        state = plant.step(Command(bank, 0.0, 50.0))
        xs.append(state.position_m[:2])
    xs = np.array(xs[-6000:])  # after the roll-in: points on a circle; algebraic (Kasa) circle fit
    A = np.column_stack([2 * xs, np.ones(len(xs))])
    cx, cy, c = np.linalg.lstsq(A, (xs**2).sum(axis=1), rcond=None)[0]
    radius = math.sqrt(c + cx**2 + cy**2)
    assert radius == pytest.approx(50.0**2 / (9.80665 * math.tan(bank)), rel=2e-3)
    # Positive bank turns right: the course decreases (clockwise seen from above).
    assert point_mass_derivative([0, 0, 0, 0.3, 0.0, 50.0, bank], [bank, 0, 50], [0, 0, 0], LAGS)[3] < 0


def test_rk4_matches_fine_euler_and_wind_adds_to_ground_velocity():
    state = [0.0, 0.0, 100.0, 0.5, 0.05, 45.0, 0.2]
    u, wind = [-0.3, 0.02, 52.0], [3.0, -2.0, 0.5]
    coarse = rk4_step(state, u, wind, LAGS, 0.2)
    fine = list(state)
    for _ in range(20000):
        d = point_mass_derivative(fine, u, wind, LAGS)
        fine = [s + 1e-5 * k for s, k in zip(fine, d)]
    assert np.allclose(coarse, fine, atol=1e-3)
    plant = PointMassPlant(LAGS, wind_mps=wind)
    s0 = plant.reset(InitialCondition((0.0, 0.0, 100.0), 0.0, 0.0, 40.0))
    assert np.allclose(s0.velocity_mps, [43.0, -2.0, 0.5])


def test_plant_detects_terrain_strike():
    class Wall:
        def height(self, x, y):
            return np.where(np.asarray(x) > 200.0, 1000.0, 0.0)

    plant = PointMassPlant(LAGS, terrain=Wall())
    plant.reset(InitialCondition((0.0, 0.0, 100.0), 0.0, 0.0, 50.0))
    for _ in range(120 * 10):
        plant.step(Command(0.0, 0.0, 50.0))
        if plant.termination is not None:
            break
    assert plant.termination is Termination.TERRAIN_STRIKE


def test_point_mass_advance_is_the_same_flight_as_single_steps():
    lags = InnerLoopLags(1.0, 0.8, 6.0)
    start = InitialCondition((0.0, 0.0, 500.0), 0.3, 0.0, 50.0)
    first, second = PointMassPlant(lags, terrain=Hill()), PointMassPlant(lags, terrain=Hill())
    first.reset(start)
    second.reset(start)
    command = Command(0.3, 0.05, 55.0)
    for _ in range(50):
        for _ in range(12):
            a = first.step(command)
        b = second.advance(command, 12)
        assert state_row(a) == state_row(b)
