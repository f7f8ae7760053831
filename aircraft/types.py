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

import enum
from dataclasses import dataclass, field

import numpy as np

GRAVITY_MPS2 = 9.80665  # standard gravity, the one value every module uses


def _readonly_vector(values) -> np.ndarray:
    array = np.array(values, dtype=float, copy=True).reshape(3)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class Envelope:
    """What an airframe can fly, with the airframe's stated safety margin already applied."""

    cruise_speed_mps: float
    min_speed_mps: float
    max_speed_mps: float
    max_bank_rad: float
    min_turn_radius_m: float
    max_climb_rad: float
    max_descent_rad: float  # magnitude of the steepest steady descent, positive
    min_clearance_m: float

    @property
    def max_curvature_per_m(self) -> float:
        return 1.0 / self.min_turn_radius_m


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

    def __post_init__(self) -> None:
        object.__setattr__(self, "position_m", _readonly_vector(self.position_m))
        object.__setattr__(self, "velocity_mps", _readonly_vector(self.velocity_mps))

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


class TrimError(RuntimeError):
    """JSBSim could not trim the aircraft at the requested condition."""
