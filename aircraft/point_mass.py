"""Point-mass aircraft: the guidance-level model of a fixed wing with first-order inner loops.

State (7): ``x, y, z`` (ENU m), ``course`` (direction of the *air* velocity from east, CCW, rad),
``flight_path`` (climb angle of the air velocity, rad), ``airspeed`` (m/s), ``bank`` (rad).
Command (3): bank, flight-path angle and airspeed, each followed through a first-order lag with
the airframe's identified time constants (the closed inner loops of the autopilot)::

    x' = V cos(gamma) cos(chi) + w_x        gamma' = (gamma_c - gamma) / tau_gamma
    y' = V cos(gamma) sin(chi) + w_y        V'     = (V_c - V) / tau_V
    z' = V sin(gamma)          + w_z        phi'   = (phi_c - phi) / tau_roll
    chi' = -g tan(phi) / V                  (positive bank turns right, see aircraft.types)

This is the standard kinematic coordinated-turn model (e.g. Beard & McLain, *Small Unmanned
Aircraft*, Princeton 2012, ch. 9). :func:`point_mass_derivative` is written once against a math
module, so the same definition runs on floats (``math``), arrays (``numpy``) and CasADi symbols
(``casadi``): the plant integrates it and the NMPC predicts with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aircraft.airframe import HardLimits
from aircraft.plant import TerrainUnder, termination_of
from aircraft.types import GRAVITY_MPS2, AircraftState, Command, InitialCondition, Termination
from flightworthy.protocols import HeightField

N_STATES = 7  # x_m, y_m, z_m, course_rad, flight_path_rad, airspeed_mps, bank_rad
N_COMMANDS = 3


@dataclass(frozen=True)
class InnerLoopLags:
    """Time constants (s) of the closed inner loops: command -> achieved bank / climb / airspeed."""

    tau_roll_s: float
    tau_flight_path_s: float
    tau_airspeed_s: float

    def __post_init__(self) -> None:
        for name in ("tau_roll_s", "tau_flight_path_s", "tau_airspeed_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive")


def point_mass_derivative(state, command, wind_mps, lags: InnerLoopLags, m=math) -> list:
    """Time derivative of the 7 states as a list (combine with ``np.array`` or ``ca.vertcat``).

    ``state`` and ``command`` are indexable (floats, numpy arrays or CasADi vectors), ``wind_mps``
    a constant ENU vector (ground velocity = air velocity + wind), ``m`` the math module whose
    ``cos``, ``sin`` and ``tan`` apply to the entries.
    """
    chi, gamma, speed, bank = state[3], state[4], state[5], state[6]
    horizontal = speed * m.cos(gamma)
    return [
        horizontal * m.cos(chi) + wind_mps[0],
        horizontal * m.sin(chi) + wind_mps[1],
        speed * m.sin(gamma) + wind_mps[2],
        -GRAVITY_MPS2 * m.tan(bank) / speed,
        (command[1] - gamma) / lags.tau_flight_path_s,
        (command[2] - speed) / lags.tau_airspeed_s,
        (command[0] - bank) / lags.tau_roll_s,
    ]


def rk4_step(state, command, wind_mps, lags: InnerLoopLags, dt_s: float, m=math) -> list:
    """One classical Runge-Kutta step of :func:`point_mass_derivative` (list in, list out)."""
    k1 = point_mass_derivative(state, command, wind_mps, lags, m)
    s2 = [s + 0.5 * dt_s * k for s, k in zip(state, k1)]
    k2 = point_mass_derivative(s2, command, wind_mps, lags, m)
    s3 = [s + 0.5 * dt_s * k for s, k in zip(state, k2)]
    k3 = point_mass_derivative(s3, command, wind_mps, lags, m)
    s4 = [s + dt_s * k for s, k in zip(state, k3)]
    k4 = point_mass_derivative(s4, command, wind_mps, lags, m)
    return [s + dt_s / 6.0 * (a + 2.0 * b + 2.0 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4)]


class PointMassPlant:
    """The point-mass model as a plant: RK4 at ``dt_s`` (1/120 s), constant wind, no turbulence.

    It starts exactly trimmed (bank 0, commanded climb and airspeed reached) and ends flights
    with the JSBSim plant's own rules (:func:`aircraft.plant.detect_termination`: NaN, terrain
    strike, leaving the terrain's map, stall, loss of control), given the airframe's hard limits.
    ``terrain`` is any object with ``height(x, y)`` (and optionally ``x_bounds_m``/``y_bounds_m``);
    the height under the aircraft comes from :class:`aircraft.plant.TerrainUnder` (exact near the
    ground, a local plane refreshed every ``terrain_refresh_m`` elsewhere), as in the JSBSim plant.
    """

    def __init__(
        self,
        lags: InnerLoopLags,
        *,
        limits: HardLimits | None = None,
        wind_mps=(0.0, 0.0, 0.0),
        terrain: HeightField | None = None,
        dt_s: float = 1.0 / 120.0,
        terrain_refresh_m: float = 5.0,
    ):
        self.lags = lags
        self.limits = limits or HardLimits(max_abs_bank_rad=math.radians(80.0), max_abs_pitch_rad=math.radians(60.0),
                                           stall_airspeed_mps=0.0)
        self.wind_mps = tuple(float(w) for w in np.asarray(wind_mps, dtype=float).reshape(3))
        self.terrain = terrain
        self._x_bounds = getattr(terrain, "x_bounds_m", None)
        self._y_bounds = getattr(terrain, "y_bounds_m", None)
        self.dt_s = float(dt_s)
        self.terrain_refresh_m = float(terrain_refresh_m)
        self._under: TerrainUnder | None = None
        self._terrain_now_m = 0.0
        self.termination: Termination | None = None
        self._state: list[float] | None = None
        self._t_s = 0.0

    @classmethod
    def from_airframe(cls, airframe, **kwargs) -> PointMassPlant:
        """Built with an airframe's identified time constants and hard limits."""
        return cls(lags_of(airframe), limits=airframe.limits, **kwargs)

    def reset(self, initial: InitialCondition, *, seed: int | None = None) -> AircraftState:
        """Start trimmed at ``initial`` (the seed is accepted for the protocol; nothing is random)."""
        p = initial.position_m
        self._state = [float(p[0]), float(p[1]), float(p[2]), float(initial.course_rad),
                       float(initial.flight_path_rad), float(initial.airspeed_mps), 0.0]
        self._t_s = 0.0
        self.termination = None
        self._under = None if self.terrain is None else TerrainUnder(self.terrain, refresh_m=self.terrain_refresh_m)
        self._terrain_now_m = 0.0 if self._under is None else self._under.exact_height(float(p[0]), float(p[1]))
        return self._observe()

    def step(self, command: Command) -> AircraftState:
        """Advance one ``dt_s`` holding ``command``."""
        return self.advance(command, 1)

    def advance(self, command: Command, n_steps: int) -> AircraftState:
        """Up to ``n_steps`` steps holding ``command``, stopping at a terminal condition; the last state.

        The same as :meth:`step` ``n_steps`` times, without a state object per step. Like
        :meth:`step` it keeps stepping after a termination if asked (the first reason is kept).
        """
        if self._state is None:
            raise RuntimeError("PointMassPlant.step called before reset")
        u = (command.bank_rad, command.flight_path_rad, command.airspeed_mps)
        wind, lags, dt_s, under = self.wind_mps, self.lags, self.dt_s, self._under
        state, t_s, terrain_m = self._state, self._t_s, self._terrain_now_m
        for _ in range(max(1, int(n_steps))):
            state = rk4_step(state, u, wind, lags, dt_s)
            t_s += dt_s
            x, y, z, chi, gamma, speed, bank = state
            if under is not None:
                terrain_m = under.height(x, y, z)
            if self.termination is None:
                horizontal = speed * math.cos(gamma)
                vx, vy, vz = horizontal * math.cos(chi) + wind[0], horizontal * math.sin(chi) + wind[1], speed * math.sin(gamma) + wind[2]
                yaw = math.atan2(math.sin(chi), math.cos(chi))
                self.termination = termination_of(
                    x, y, z, x + y + z + bank + gamma + yaw + speed + vx + vy + vz, terrain_m, speed, bank, gamma,
                    limits=self.limits, x_bounds_m=self._x_bounds, y_bounds_m=self._y_bounds)
                if self.termination is not None:
                    break
        self._state, self._t_s, self._terrain_now_m = state, t_s, terrain_m
        return self._observe()

    def close(self) -> None:
        self._state = None

    def _observe(self) -> AircraftState:
        x, y, z, chi, gamma, speed, bank = self._state
        horizontal = speed * math.cos(gamma)
        w = self.wind_mps
        velocity = (horizontal * math.cos(chi) + w[0], horizontal * math.sin(chi) + w[1], speed * math.sin(gamma) + w[2])
        terrain_m = self._terrain_now_m
        return AircraftState(
            t_s=self._t_s, position_m=(x, y, z), velocity_mps=velocity, roll_rad=bank,
            pitch_rad=gamma, yaw_rad=math.atan2(math.sin(chi), math.cos(chi)), airspeed_mps=speed,
            terrain_m=terrain_m, wind_mps=w,
        )


def lags_of(airframe) -> InnerLoopLags:
    """The inner-loop time constants identified for an :class:`aircraft.airframe.Airframe`."""
    tc = airframe.time_constants
    return InnerLoopLags(tc.roll_s, tc.flight_path_s, tc.airspeed_s)
