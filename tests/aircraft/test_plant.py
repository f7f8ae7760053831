"""Plant helpers shared by both plants (aircraft/plant.py): wind, termination reasons, the terrain under the aircraft."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aircraft.airframe import load_airframe
from aircraft.plant import TerrainUnder, Wind, detect_termination
from aircraft.types import AircraftState, Termination
from tests.helpers.plants import Hill


def test_wind_from_west_blows_east():
    east, north = Wind(10.0, math.radians(270.0)).east_north_mps
    assert east == pytest.approx(10.0) and north == pytest.approx(0.0, abs=1e-9)


def _state(**changes) -> AircraftState:
    values = dict(t_s=0.0, position_m=(100.0, 100.0, 500.0), velocity_mps=(50.0, 0.0, 0.0), roll_rad=0.0,
                  pitch_rad=0.0, yaw_rad=0.0, airspeed_mps=50.0, terrain_m=100.0)
    values.update(changes)
    return AircraftState(**values)


@pytest.mark.parametrize(
    "changes, expected",
    [
        ({}, None),
        ({"roll_rad": math.nan}, Termination.NAN),
        ({"position_m": (100.0, 100.0, 100.0)}, Termination.TERRAIN_STRIKE),
        ({"position_m": (100.0, 100.0, 99.0)}, Termination.TERRAIN_STRIKE),
        ({"position_m": (-1.0, 100.0, 500.0)}, Termination.LEFT_MAP),
        ({"position_m": (100.0, 1001.0, 500.0)}, Termination.LEFT_MAP),
        ({"airspeed_mps": 20.0}, Termination.STALL),
        ({"roll_rad": math.radians(-70.0)}, Termination.LOSS_OF_CONTROL),
        ({"pitch_rad": math.radians(40.0)}, Termination.LOSS_OF_CONTROL),
    ],
)
def test_detect_termination_reasons(changes, expected):
    limits = load_airframe("c172p").limits
    reason = detect_termination(_state(**changes), limits=limits, x_bounds_m=(0.0, 1000.0), y_bounds_m=(0.0, 1000.0))
    assert reason is expected


def test_detect_termination_uses_the_terrain_object_when_given():
    class Wall:
        def height(self, x_m, y_m):
            return 600.0

    limits = load_airframe("c172p").limits
    assert detect_termination(_state(), limits=limits) is None
    assert detect_termination(_state(), limits=limits, terrain=Wall()) is Termination.TERRAIN_STRIKE


def test_terrain_under_is_exact_near_the_ground_and_close_elsewhere():
    hill = Hill()
    under = TerrainUnder(hill, refresh_m=5.0, exact_below_m=25.0)
    rng = np.random.default_rng(3)
    x, y = 900.0, 0.0
    worst = 0.0
    for _ in range(400):
        x, y = x + rng.uniform(0.3, 0.6), y + rng.uniform(-0.2, 0.2)
        exact = float(hill.height(x, y))
        high = under.height(x, y, exact + 300.0)
        worst = max(worst, abs(high - exact))
        assert under.height(x, y, exact + 10.0) == pytest.approx(exact, abs=1e-9)  # near the ground: exact
    assert 0.0 < worst < 0.02  # a plane refreshed every 5 m is within centimetres on a 400 m hill
    always = TerrainUnder(hill, refresh_m=0.0)
    always.height(1000.0, 0.0, 1e4)
    assert always.height(1000.4, 0.1, 1e4) == pytest.approx(float(hill.height(1000.4, 0.1)), abs=1e-9)
    assert math.isnan(always.height(math.nan, 0.0, 100.0))


def test_terrain_under_refreshes_less_often_high_above_the_ground_and_stays_close():
    hill = Hill()
    calls = []

    class Counting:
        def height(self, x_m, y_m):
            calls.append(1)
            return hill.height(x_m, y_m)

    worst = {}
    for above_m in (30.0, 300.0):
        calls.clear()
        under = TerrainUnder(Counting(), refresh_m=5.0, exact_below_m=25.0)
        errors = []
        for x in np.arange(500.0, 2500.0, 0.45):  # 2 km at 54 m/s and 120 Hz, over the hill's top
            exact = float(hill.height(x, 200.0))
            errors.append(abs(under.height(x, 200.0, exact + above_m) - exact))
        worst[above_m] = (len(calls), max(errors))
    assert worst[30.0][0] >= 2000.0 / 5.5  # low: a plane every 5 m of travel (steps of 0.45 m: 5.4 m)
    assert worst[300.0][0] < 0.45 * worst[30.0][0]  # high: 1/20 of the height above 25 m, 13.75 m here
    assert worst[300.0][1] < 1.0  # within decimetres 300 m above a 400 m hill (curvature x d^2 / 2: 0.47 m)
