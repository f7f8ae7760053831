"""Terrains under the plant tests' flights (duck-typed like the project's: ``height`` and map bounds), and a
state as one row of numbers, for comparing flights exactly."""

from __future__ import annotations

import numpy as np


class Flat:
    """Flat ground at 0 m under a 100 km x 100 km map: room for any JSBSim flight of the tests."""

    x_bounds_m = (-50_000.0, 50_000.0)
    y_bounds_m = (-50_000.0, 50_000.0)

    def height(self, x_m, y_m):
        return 0.0


class Hill:
    """One Gaussian hill, vectorized like the project's terrains."""

    x_bounds_m = (-5000.0, 5000.0)
    y_bounds_m = (-5000.0, 5000.0)

    def __init__(self, x0_m=1500.0, y0_m=200.0, h_m=400.0, s_m=400.0):
        self.x0_m, self.y0_m, self.h_m, self.s_m = x0_m, y0_m, h_m, s_m

    def height(self, x_m, y_m):
        x, y = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
        return self.h_m * np.exp(-((x - self.x0_m) ** 2 + (y - self.y0_m) ** 2) / self.s_m**2)


def state_row(s):
    """Every number of an :class:`aircraft.types.AircraftState` (time, position, velocity, attitude, airspeed, terrain)."""
    return [s.t_s, *s.position_m, *s.velocity_mps, s.roll_rad, s.pitch_rad, s.yaw_rad, s.airspeed_mps, s.terrain_m]
