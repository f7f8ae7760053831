"""The plant seam's helpers: stepping a plant, wind, turbulence levels and terminal conditions.

A plant (:class:`flightworthy.protocols.Plant`) is reset to a trimmed initial condition, then stepped one ``dt_s`` at a time with a
guidance-level :class:`~aircraft.types.Command`. When it detects a terminal condition it sets
``termination``; the closed loop (``flight/``) stops then. Time-out is the closed loop's call.

:func:`detect_termination` is plant-agnostic so the JSBSim and point-mass plants end flights for
the same reasons at the same thresholds (JSBSim itself has no crash detection: its landing gear
would push the aircraft over a ridge).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aircraft.airframe import HardLimits
from aircraft.types import TURBULENCE_LEVELS as TURBULENCE_LEVELS  # re-exported: the plants and the CLI read it here
from aircraft.types import AircraftState, Command, Termination
from flightworthy.protocols import HeightField, Plant


@dataclass(frozen=True)
class Wind:
    """Steady wind: speed and the meteorological direction it blows FROM (rad, clockwise from true north)."""

    speed_mps: float
    from_rad: float

    @property
    def east_north_mps(self) -> tuple[float, float]:
        """The air-mass velocity (where the wind blows TO) in true east and north (a map's grid axes differ
        by its convergence: :class:`aircraft.jsbsim_adapter.GeodeticFrame`)."""
        return (-self.speed_mps * math.sin(self.from_rad), -self.speed_mps * math.cos(self.from_rad))


def advance(plant: Plant, command: Command, n_steps: int) -> AircraftState:
    """``n_steps`` plant steps holding ``command``, stopping at a termination; the last state.

    Uses the plant's own ``advance`` when it has one (the JSBSim and point-mass plants do: no state
    object per step), else calls ``step`` in a loop.
    """
    fast = getattr(plant, "advance", None)
    if fast is not None:
        return fast(command, n_steps)
    state = None
    for _ in range(max(1, int(n_steps))):
        state = plant.step(command)
        if plant.termination is not None:
            break
    return state


def detect_termination(
    state: AircraftState,
    *,
    limits: HardLimits,
    terrain: HeightField | None = None,
    x_bounds_m: tuple[float, float] | None = None,
    y_bounds_m: tuple[float, float] | None = None,
) -> Termination | None:
    """Why the flight must end now, or None. Checked in order: NaN, terrain strike, left map, stall, loss of control.

    Terrain strike: altitude at or below the terrain under the aircraft (``terrain.height`` if given,
    else ``state.terrain_m``). Left map: horizontal position outside the bounds. Stall: airspeed below
    ``limits.stall_airspeed_mps``. Loss of control: |bank| or |pitch| beyond the hard limits.
    """
    x, y, z = (float(v) for v in state.position_m)
    vx, vy, vz = (float(v) for v in state.velocity_mps)
    # NaN and infinities propagate through a sum (an overflow to inf is a failure too).
    finite_sum = x + y + z + state.roll_rad + state.pitch_rad + state.yaw_rad + state.airspeed_mps + vx + vy + vz
    if not math.isfinite(finite_sum):
        return Termination.NAN
    ground_m = float(terrain.height(x, y)) if terrain is not None else float(state.terrain_m)
    return termination_of(x, y, z, finite_sum, ground_m, state.airspeed_mps, state.roll_rad, state.pitch_rad,
                          limits=limits, x_bounds_m=x_bounds_m, y_bounds_m=y_bounds_m)


def termination_of(x_m: float, y_m: float, z_m: float, finite_sum: float, ground_m: float, airspeed_mps: float,
                   roll_rad: float, pitch_rad: float, *, limits: HardLimits,
                   x_bounds_m: tuple[float, float] | None = None,
                   y_bounds_m: tuple[float, float] | None = None) -> Termination | None:
    """:func:`detect_termination` on plain floats (the plants' per-step fast path, no state object).

    ``finite_sum`` is the sum of every state value (non-finite if any of them is NaN or infinite).
    """
    if not math.isfinite(finite_sum):
        return Termination.NAN
    if z_m <= ground_m:
        return Termination.TERRAIN_STRIKE
    if x_bounds_m is not None and not x_bounds_m[0] <= x_m <= x_bounds_m[1]:
        return Termination.LEFT_MAP
    if y_bounds_m is not None and not y_bounds_m[0] <= y_m <= y_bounds_m[1]:
        return Termination.LEFT_MAP
    if airspeed_mps < limits.stall_airspeed_mps:
        return Termination.STALL
    if abs(roll_rad) > limits.max_abs_bank_rad or abs(pitch_rad) > limits.max_abs_pitch_rad:
        return Termination.LOSS_OF_CONTROL
    return None


class TerrainUnder:
    """The terrain height under a moving aircraft, cheaply, for a plant stepped at 120 Hz.

    A terrain query costs tens of microseconds (several JSBSim steps), so the height is evaluated
    exactly together with its local gradient (one vectorized 3-point call) and extrapolated on
    that plane until the aircraft has moved ``refresh_m`` horizontally (the error is
    ``curvature * d^2 / 2``: millimetres to centimetres for 5 m on any real terrain), or, high
    above the ground, a twentieth of its height above ``exact_below_m`` (to come that much closer
    to the ground over that distance, terrain and descent together would need a slope of 20, 87 deg;
    the error, decimetres there, only moves the AGL that JSBSim's ground effect and gear never
    use that high: four scenario flights were bit-identical to a refresh every 5 m). Within
    ``exact_below_m`` of the (extrapolated) ground every step is exact, so a terrain strike is
    detected, and reported, at exactly the height ``terrain.height`` gives. ``refresh_m = 0``
    evaluates exactly at every step.
    """

    HIGH_REFRESH_FRACTION = 1.0 / 20.0  # of the height above exact_below_m, travelled between refreshes

    def __init__(self, terrain: HeightField, *, refresh_m: float = 5.0, exact_below_m: float = 25.0,
                 gradient_step_m: float = 1.0):
        self.terrain = terrain
        self.refresh_m = float(refresh_m)
        self.refresh_sq_m2 = self.refresh_m ** 2  # of the plane in use
        self.exact_below_m = float(exact_below_m)
        self.step_m = float(gradient_step_m)
        self._x0 = self._y0 = math.nan  # nothing evaluated yet: the first query is exact
        self._h0 = self._gx = self._gy = 0.0
        self.exact = False  # whether the last height returned was an exact evaluation

    def _evaluate(self, x_m: float, y_m: float, z_m: float = -math.inf) -> float:
        d = self.step_m
        h = self.terrain.height(np.array([x_m, x_m + d, x_m]), np.array([y_m, y_m, y_m + d]))
        h0, hx, hy = h.tolist() if getattr(h, "shape", None) == (3,) else np.broadcast_to(np.asarray(h, dtype=float), (3,)).tolist()
        self._x0, self._y0, self._h0 = x_m, y_m, h0
        self._gx, self._gy = (hx - h0) / d, (hy - h0) / d
        if self.refresh_m > 0.0:
            reach_m = max(self.refresh_m, (z_m - h0 - self.exact_below_m) * self.HIGH_REFRESH_FRACTION)
            self.refresh_sq_m2 = reach_m * reach_m
        self.exact = True
        return self._h0

    def exact_height(self, x_m: float, y_m: float) -> float:
        """The exact height (and the plane refreshed there)."""
        return self._evaluate(x_m, y_m)

    def height(self, x_m: float, y_m: float, z_m: float) -> float:
        """Height under ``(x_m, y_m)`` for an aircraft at ``z_m`` (NaN for a non-finite position)."""
        dx, dy = x_m - self._x0, y_m - self._y0
        if not dx * dx + dy * dy <= self.refresh_sq_m2:  # also true for NaN (first call, bad position)
            if not (math.isfinite(x_m) and math.isfinite(y_m)):
                self.exact = True
                return math.nan
            return self._evaluate(x_m, y_m, z_m)
        h = self._h0 + self._gx * dx + self._gy * dy
        if z_m - h < self.exact_below_m:
            return self._evaluate(x_m, y_m, z_m)
        self.exact = False
        return h
