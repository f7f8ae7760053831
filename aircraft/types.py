"""Aircraft-level data types shared by the plants, the autopilot and the controllers.

Frame and sign conventions (local ENU, SI, radians):

* position ``(x east, y north, z up)`` in m, z above the terrain datum;
* ``course_rad`` / ``yaw_rad``: direction in the horizontal plane measured from east (+x),
  counter-clockwise positive (so north is +pi/2). JSBSim's compass heading psi converts as
  ``yaw = pi/2 - psi`` inside the JSBSim adapter only;
* ``roll_rad`` / ``bank_rad``: positive right wing down, which turns the aircraft to the right,
  i.e. *decreases* the ENU course: ``d course / dt = -g tan(bank) / V`` in a coordinated turn;
* ``flight_path_rad``: climb angle of the velocity, positive up.
"""

from __future__ import annotations

import bisect
import enum
import math
from dataclasses import dataclass, field

import numpy as np

from flightworthy.arrays import readonly
from flightworthy.geodesy import GRAVITY_MPS2 as GRAVITY_MPS2

TURBULENCE_LEVELS = ("none", "light", "moderate", "severe")  # the plants' levels; airframe files key margins by them


def _readonly_vector(values) -> np.ndarray:
    return readonly(np.reshape(values, 3))


@dataclass(frozen=True)
class Envelope:
    """What an airframe can fly, with the airframe's stated safety margin already applied.

    The corridor (how far a flight may stray from its plan) and the service ceiling default to
    ``inf`` ("not stated") so that an envelope written by hand, e.g. in a test, needs neither;
    every envelope an airframe file yields states all three.
    """

    cruise_speed_mps: float  # the true airspeed flights are flown (and controllers command) at
    min_speed_mps: float
    max_speed_mps: float
    max_bank_rad: float
    min_turn_radius_m: float
    max_climb_rad: float
    max_descent_rad: float  # magnitude of the steepest steady descent, positive
    min_clearance_m: float
    max_lateral_deviation_m: float = math.inf  # corridor half-width around the plan, horizontal
    max_vertical_deviation_m: float = math.inf  # corridor half-height around the plan
    service_ceiling_m: float = math.inf  # highest altitude with a 100 ft/min (0.508 m/s) climb at cruise

    @property
    def max_curvature_per_m(self) -> float:
        return 1.0 / self.min_turn_radius_m


def _readonly_levels(values, name: str, count: int | None) -> np.ndarray:
    array = readonly(values)
    if array.ndim != 1 or (count is not None and array.size != count) or not np.all(np.isfinite(array)):
        raise ValueError(f"EnvelopeTable.{name}: expected {count or 'at least 2'} finite values, got {values!r}")
    return array


_TABLE_ARRAYS = ("min_speed_mps", "max_speed_mps", "max_climb_rad", "max_descent_rad", "min_turn_radius_m", "flight_speed_mps")


def _interp_levels(levels: list, rows: list, slopes: list, x: float) -> tuple:
    """``np.interp(x, levels, column)`` for every column of ``rows`` (one tuple per level), on plain floats.

    numpy's arithmetic, term by term: clamped at the ends (NaN in, NaN out), the level's value at a
    level, else ``slope * (x - x_j) + y_j`` with ``slope = (y_{j+1} - y_j) / (x_{j+1} - x_j)``
    (``slopes``: one tuple per interval, computed once).
    """
    if not x > levels[0]:
        return rows[0] if x == x else tuple(x for _ in rows[0])
    if x >= levels[-1]:
        return rows[-1]
    j = bisect.bisect_right(levels, x) - 1
    d = x - levels[j]
    return tuple(slope * d + value for value, slope in zip(rows[j], slopes[j]))


def _levels_and_slopes(altitude: list, columns) -> tuple[list, list]:
    rows = list(zip(*(column.tolist() for column in columns)))
    slopes = [tuple((b - a) / (altitude[j + 1] - altitude[j]) for a, b in zip(rows[j], rows[j + 1]))
              for j in range(len(altitude) - 1)]
    return rows, slopes


@dataclass(frozen=True, eq=False)
class EnvelopeTable:
    """The envelope as a function of altitude, margins applied: one value per level of ``altitude_m``.

    Performance falls with altitude (the c172p's max climb at cruise halves from sea level to 3 km)
    and the stall speed in true airspeed rises, so a plan is judged by the envelope at the altitude
    it flies, not at one reference altitude. Between levels every quantity is interpolated
    linearly in altitude; outside the table the nearest end level holds (clamped, not
    extrapolated): below the lowest level the lowest level's values, above the highest the
    highest's (the table ends at the service ceiling, above which the airframe cannot climb at
    100 ft/min; checking that a plan stays below it is the caller's job).

    ``flight_speed_mps`` is the true airspeed flown at each level, ``max(cruise_speed_mps,
    min_speed_mps)`` (our controllers command true airspeed, and the stall speed in true airspeed
    grows with altitude), and ``min_turn_radius_m`` is the radius at that speed and the planning
    bank. Arrays are read-only; equality is identity (arrays have no single truth value).
    """

    altitude_m: np.ndarray
    min_speed_mps: np.ndarray
    max_speed_mps: np.ndarray
    max_climb_rad: np.ndarray
    max_descent_rad: np.ndarray  # magnitudes, positive
    min_turn_radius_m: np.ndarray
    flight_speed_mps: np.ndarray
    cruise_speed_mps: float  # the design cruise speed
    max_bank_rad: float
    min_clearance_m: float
    service_ceiling_m: float
    max_lateral_deviation_m: float = math.inf
    max_vertical_deviation_m: float = math.inf

    def __post_init__(self) -> None:
        altitude = _readonly_levels(self.altitude_m, "altitude_m", None)
        if altitude.size < 2 or np.any(np.diff(altitude) <= 0.0):
            raise ValueError(f"EnvelopeTable.altitude_m: expected at least 2 strictly ascending altitudes, got {altitude.tolist()}")
        object.__setattr__(self, "altitude_m", altitude)
        for name in _TABLE_ARRAYS:
            object.__setattr__(self, name, _readonly_levels(getattr(self, name), name, altitude.size))
        # The columns of at() and bounds_at() level by level as Python floats, with their slopes.
        levels = altitude.tolist()
        object.__setattr__(self, "_levels", levels)
        object.__setattr__(self, "_bounds", _levels_and_slopes(
            levels, (self.min_speed_mps, self.max_speed_mps, self.max_climb_rad, self.max_descent_rad)))
        object.__setattr__(self, "_speeds", _levels_and_slopes(
            levels, (self.flight_speed_mps, self.min_turn_radius_m / self.flight_speed_mps**2)))

    def _interp(self, values: np.ndarray, altitude_m) -> np.ndarray:
        return np.interp(np.asarray(altitude_m, dtype=float), self.altitude_m, values)

    def _radius_per_speed2(self, altitude_m) -> np.ndarray:
        """R / V^2 = 1 / (g tan(planning bank)): the same at every level of a table built from one airframe."""
        return self._interp(self.min_turn_radius_m / self.flight_speed_mps**2, altitude_m)

    def flight_speed_mps_at(self, altitude_m) -> np.ndarray:
        return self._interp(self.flight_speed_mps, altitude_m)

    def min_turn_radius_m_at(self, altitude_m) -> np.ndarray:
        """V(h)^2 / (g tan(planning bank)) with V(h) the interpolated flight speed (a radius is not linear in h)."""
        return self._radius_per_speed2(altitude_m) * self.flight_speed_mps_at(altitude_m) ** 2

    def max_curvature_per_m_at(self, altitude_m) -> np.ndarray:
        return 1.0 / self.min_turn_radius_m_at(altitude_m)

    def max_climb_rad_at(self, altitude_m) -> np.ndarray:
        return self._interp(self.max_climb_rad, altitude_m)

    def max_descent_rad_at(self, altitude_m) -> np.ndarray:
        return self._interp(self.max_descent_rad, altitude_m)

    def min_speed_mps_at(self, altitude_m) -> np.ndarray:
        return self._interp(self.min_speed_mps, altitude_m)

    def max_speed_mps_at(self, altitude_m) -> np.ndarray:
        return self._interp(self.max_speed_mps, altitude_m)

    def bounds_at(self, altitude_m: float) -> tuple[float, float, float, float]:
        """``(min_speed_mps, max_speed_mps, max_climb_rad, max_descent_rad)`` at ``altitude_m``: :meth:`at`'s
        numbers on plain floats without an :class:`Envelope` (a controller asks at every control step,
        where seven ``np.interp`` calls cost about a tenth of the step; the same numbers as they give)."""
        return _interp_levels(self._levels, *self._bounds, float(altitude_m))

    def bound_levels(self) -> tuple[list, list, list]:
        """``(levels, rows, slopes)`` behind :meth:`bounds_at`: the altitudes, each level's four bounds
        and each interval's slopes, as Python floats (for compiled code that interpolates the same way)."""
        return self._levels, *self._bounds

    def at(self, altitude_m: float) -> Envelope:
        """The envelope at ``altitude_m``: linear interpolation between levels, clamped at the table's ends.

        Its ``cruise_speed_mps`` is the flight speed there (what controllers should command), its
        ``min_turn_radius_m`` the radius at that speed and the planning bank.
        """
        h = float(altitude_m)
        low, high, climb, descent = self.bounds_at(h)
        cruise, radius_per_speed2 = _interp_levels(self._levels, *self._speeds, h)
        return Envelope(
            cruise_speed_mps=cruise,
            min_speed_mps=low,
            max_speed_mps=high,
            max_bank_rad=self.max_bank_rad,
            min_turn_radius_m=radius_per_speed2 * cruise**2,
            max_climb_rad=climb,
            max_descent_rad=descent,
            min_clearance_m=self.min_clearance_m,
            max_lateral_deviation_m=self.max_lateral_deviation_m,
            max_vertical_deviation_m=self.max_vertical_deviation_m,
            service_ceiling_m=self.service_ceiling_m,
        )


@dataclass(frozen=True)
class Command:
    """Guidance-level command to the autopilot."""

    bank_rad: float
    flight_path_rad: float
    airspeed_mps: float


@dataclass(frozen=True)
class InitialCondition:
    """Where and how a flight starts: trimmed at this position, course, climb angle and airspeed."""

    position_m: np.ndarray
    course_rad: float
    flight_path_rad: float
    airspeed_mps: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "position_m", _readonly_vector(self.position_m))


@dataclass(frozen=True)
class AircraftState:
    """The aircraft at one instant, in local ENU."""

    t_s: float
    position_m: np.ndarray  # (3,)
    velocity_mps: np.ndarray  # (3,) inertial (ground) velocity
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    airspeed_mps: float
    terrain_m: float = field(default=0.0)  # terrain height under the aircraft
    wind_mps: np.ndarray = field(default=(0.0, 0.0, 0.0))  # (3,) the air mass's velocity here, turbulence included

    def __post_init__(self) -> None:
        object.__setattr__(self, "position_m", _readonly_vector(self.position_m))
        object.__setattr__(self, "velocity_mps", _readonly_vector(self.velocity_mps))
        object.__setattr__(self, "wind_mps", _readonly_vector(self.wind_mps))

    @property
    def course_rad(self) -> float:
        return float(np.arctan2(self.velocity_mps[1], self.velocity_mps[0]))

    @property
    def flight_path_rad(self) -> float:
        v = self.velocity_mps
        return float(np.arctan2(v[2], np.hypot(v[0], v[1])))

    @property
    def ground_speed_mps(self) -> float:
        return float(np.linalg.norm(self.velocity_mps))


class Termination(enum.Enum):
    """Why a flight ended. The value is what flight logs and reports carry."""

    GOAL_REACHED = "goal_reached"
    TERRAIN_STRIKE = "terrain_strike"
    LEFT_MAP = "left_map"
    STALL = "stall"
    LOSS_OF_CONTROL = "loss_of_control"
    NAN = "nan"
    TIMEOUT = "timeout"
    TRIM_FAILED = "trim_failed"
    CPU_BUDGET = "cpu_budget_exceeded"  # the closed loop's CPU budget ran out (flight.closed_loop)


class TrimError(RuntimeError):
    """JSBSim could not trim the aircraft at the requested condition."""
