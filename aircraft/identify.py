"""Identify the first-order time constants of the closed autopilot loops from JSBSim step responses.

The point-mass plant (and the NMPC's prediction model) lag each command by a first-order filter
``dy/dt = (y_cmd - y) / tau``. Here each loop gets a step in its command from trimmed level
flight at cruise (the other two commands held) and ``tau`` is the least-squares fit of
``y0 + (y_cmd - y0)(1 - exp(-t / tau))`` to the JSBSim response (Ljung, *System Identification*,
2nd ed., Prentice Hall 1999, ch. 7: prediction-error fit of a parametric model). The fit error is
the RMS residual as a fraction of the step size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from aircraft.airframe import Airframe
from aircraft.types import Command, InitialCondition
from flightworthy.arrays import readonly


@dataclass(frozen=True)
class StepResponse:
    """One loop's step: the command, the JSBSim response and the fitted first-order lag."""

    quantity: str  # "bank", "flight_path" or "airspeed"
    t_s: np.ndarray
    response: np.ndarray  # SI / rad
    initial: float
    commanded: float
    tau_s: float
    fit_rms: float  # RMS residual / |commanded - initial|

    def __post_init__(self) -> None:
        for name in ("t_s", "response"):
            object.__setattr__(self, name, readonly(getattr(self, name)))

    def first_order(self, tau_s: float) -> np.ndarray:
        return first_order_response(self.t_s, self.initial, self.commanded, tau_s)


@dataclass(frozen=True)
class IdentifiedTimeConstants:
    roll: StepResponse
    flight_path: StepResponse
    airspeed: StepResponse


def first_order_response(t_s: np.ndarray, initial: float, commanded: float, tau_s: float) -> np.ndarray:
    return initial + (commanded - initial) * (1.0 - np.exp(-np.asarray(t_s) / tau_s))


def fit_rms(t_s: np.ndarray, response: np.ndarray, initial: float, commanded: float, tau_s: float) -> float:
    residual = np.asarray(response) - first_order_response(t_s, initial, commanded, tau_s)
    return float(np.sqrt(np.mean(residual**2)) / abs(commanded - initial))


class _Flat:
    def height(self, x_m, y_m):
        return 0.0


def step_response(
    airframe: Airframe, quantity: str, *, altitude_m: float, step: float, duration_s: float, seed: int = 0
) -> StepResponse:
    """Fly a step of ``step`` (rad or m/s) in one command from trimmed level flight at cruise."""
    from aircraft.jsbsim_plant import JSBSimPlant  # noqa: PLC0415 (JSBSim only when flying)

    cruise = airframe.margins.cruise_speed_mps
    plant = JSBSimPlant(airframe, _Flat())
    state = plant.reset(InitialCondition(np.array([0.0, 0.0, altitude_m]), 0.0, 0.0, cruise), seed=seed)
    read = {"bank": lambda s: s.roll_rad, "flight_path": lambda s: s.flight_path_rad, "airspeed": lambda s: s.airspeed_mps}[quantity]
    initial = {"bank": 0.0, "flight_path": 0.0, "airspeed": cruise}[quantity]
    commanded = initial + step
    command = Command(
        bank_rad=commanded if quantity == "bank" else 0.0,
        flight_path_rad=commanded if quantity == "flight_path" else 0.0,
        airspeed_mps=commanded if quantity == "airspeed" else cruise,
    )
    t0 = state.t_s
    times, values = [], []
    for _ in range(int(round(duration_s / plant.dt_s))):
        state = plant.step(command)
        times.append(state.t_s - t0)
        values.append(read(state))
    plant.close()
    t, y = np.array(times), np.array(values)
    result = minimize_scalar(lambda tau: fit_rms(t, y, initial, commanded, tau), bounds=(0.05, 60.0), method="bounded")
    tau = float(result.x)
    return StepResponse(quantity, t, y, initial, commanded, tau, fit_rms(t, y, initial, commanded, tau))


def identify_time_constants(airframe: Airframe, *, altitude_m: float | None = None) -> IdentifiedTimeConstants:
    """Bank step of 20 deg (10 s), flight-path step of 3 deg (10 s), airspeed step of +10 % of cruise (40 s)."""
    h = airframe.measured.altitude_m if altitude_m is None else altitude_m
    cruise = airframe.margins.cruise_speed_mps
    return IdentifiedTimeConstants(
        roll=step_response(airframe, "bank", altitude_m=h, step=math.radians(20.0), duration_s=10.0),
        flight_path=step_response(airframe, "flight_path", altitude_m=h, step=math.radians(3.0), duration_s=10.0),
        airspeed=step_response(airframe, "airspeed", altitude_m=h, step=0.1 * cruise, duration_s=40.0),
    )
