"""Limits that vary with altitude: the airframe's turn, climb and descent limits along a path.

An aircraft's sustained climb, steepest steady descent and minimum turn radius depend on the air
it flies in: a c172p that climbs at 7.8 deg at 1 km manages 5.3 deg at 3 km. :class:`AltitudeLimits`
holds those limits at ascending altitudes (from the airframe's envelope table) and gives them at
any altitude by linear interpolation, clamped to the end values outside the table. Both the
planner's fitness and the flyability checker read it, so a plan and its check judge every sample
by the same limit. Plain arrays: ``planners`` imports no other project package.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flightworthy.arrays import readonly

QUANTITIES = ("max_curvature_per_m", "max_climb_rad", "max_descent_rad")


@dataclass(frozen=True)
class AltitudeLimits:
    """Curvature (1/m), climb and descent (rad, descent a positive magnitude) limits at ``altitude_m``."""

    altitude_m: np.ndarray
    max_curvature_per_m: np.ndarray
    max_climb_rad: np.ndarray
    max_descent_rad: np.ndarray

    def __post_init__(self) -> None:
        altitude = np.asarray(self.altitude_m, dtype=float)
        if altitude.ndim != 1 or len(altitude) < 1 or not np.all(np.isfinite(altitude)) or np.any(np.diff(altitude) <= 0):
            raise ValueError("altitude_m must be a non-empty, strictly ascending array of finite altitudes")
        object.__setattr__(self, "altitude_m", readonly(altitude))
        for name in QUANTITIES:
            values = np.asarray(getattr(self, name), dtype=float)
            if values.shape != altitude.shape or not np.all(np.isfinite(values)) or np.any(values <= 0):
                raise ValueError(f"{name} must hold one positive, finite value per altitude")
            object.__setattr__(self, name, readonly(values))

    def at(self, quantity: str, altitude_m) -> np.ndarray:
        """``quantity`` (one of :data:`QUANTITIES`) at each altitude of ``altitude_m`` (any shape)."""
        return np.interp(altitude_m, self.altitude_m, getattr(self, quantity))

    def with_constant(self, quantity: str, value: float) -> AltitudeLimits:
        """The same limits with ``quantity`` the same ``value`` at every altitude (a scenario's override)."""
        values = {name: getattr(self, name) for name in QUANTITIES}
        values[quantity] = np.full(len(self.altitude_m), float(value))
        return AltitudeLimits(self.altitude_m, **values)
