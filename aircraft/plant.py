"""The plant seam: what every simulated aircraft offers the closed loop, and terminal conditions.

A plant is reset to a trimmed initial condition, then stepped one ``dt_s`` at a time with a
guidance-level :class:`~aircraft.types.Command`. When it detects a terminal condition it sets
``termination``; the closed loop (``flight/``) stops then. Time-out is the closed loop's call.

:func:`detect_termination` is plant-agnostic so the JSBSim and point-mass plants end flights for
the same reasons at the same thresholds (JSBSim itself has no crash detection: its landing gear
would push the aircraft over a ridge).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from aircraft.airframe import HardLimits
from aircraft.types import AircraftState, Command, InitialCondition, Termination


class HeightField(Protocol):
    """Any terrain: ``height(x_m, y_m)`` in local ENU metres (e.g. ``planners.terrain.*``)."""

    def height(self, x_m, y_m): ...


@dataclass(frozen=True)
class Wind:
    """Steady wind: speed and the meteorological direction it blows FROM (rad, clockwise from north)."""

    speed_mps: float
    from_rad: float

    @property
    def east_north_mps(self) -> tuple[float, float]:
        """The air-mass velocity (where the wind blows TO) in ENU (east, north)."""
        return (-self.speed_mps * math.sin(self.from_rad), -self.speed_mps * math.cos(self.from_rad))


TURBULENCE_LEVELS = ("none", "light", "moderate", "severe")


@runtime_checkable
class Plant(Protocol):
    """A simulated aircraft under its autopilot."""

    dt_s: float
    termination: Termination | None

    def reset(self, initial: InitialCondition, *, seed: int) -> AircraftState:
        """Start a new flight trimmed at ``initial``; raises :class:`~aircraft.types.TrimError`."""
        ...

    def step(self, command: Command) -> AircraftState:
        """Advance one ``dt_s`` with ``command`` held; sets ``termination`` on a terminal condition."""
        ...

    def close(self) -> None: ...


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
    if not math.isfinite(x + y + z + state.roll_rad + state.pitch_rad + state.yaw_rad + state.airspeed_mps + vx + vy + vz):
        return Termination.NAN
    ground_m = float(terrain.height(x, y)) if terrain is not None else float(state.terrain_m)
    if z <= ground_m:
        return Termination.TERRAIN_STRIKE
    if x_bounds_m is not None and not x_bounds_m[0] <= x <= x_bounds_m[1]:
        return Termination.LEFT_MAP
    if y_bounds_m is not None and not y_bounds_m[0] <= y <= y_bounds_m[1]:
        return Termination.LEFT_MAP
    if state.airspeed_mps < limits.stall_airspeed_mps:
        return Termination.STALL
    if abs(state.roll_rad) > limits.max_abs_bank_rad or abs(state.pitch_rad) > limits.max_abs_pitch_rad:
        return Termination.LOSS_OF_CONTROL
    return None
