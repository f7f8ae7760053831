"""Measure an airframe's flight envelope from JSBSim trims (no margins applied).

Each quantity is the edge of the interval of conditions JSBSim can trim (``do_trim(1)``, a fresh
model per trial, so a failed trim cannot poison the next one), found by a scan out from cruise and bisection (:func:`_boundary`):

* stall speed: the lowest airspeed that trims in level flight;
* max speed: the highest airspeed that trims in level flight (throttle <= 1);
* max sustained climb: the steepest flight-path angle that trims at cruise speed (throttle <= 1);
* steepest steady descent: the steepest negative flight-path angle that trims at cruise (throttle >= 0);
* cruise: the airframe's design cruise speed, with the level-flight trim throttle there;
* min turn radius at the bank limit, R = V^2 / (g tan phi_max), which holds in a coordinated turn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aircraft import jsbsim_adapter as js
from aircraft.airframe import Airframe, MeasuredEnvelope
from aircraft.types import GRAVITY_MPS2, InitialCondition, TrimError


@dataclass(frozen=True)
class Trial:
    """One trim attempt: the condition and the trimmed throttle (NaN if the trim failed)."""

    airspeed_mps: float
    flight_path_rad: float
    throttle: float

    @property
    def trimmed(self) -> bool:
        return math.isfinite(self.throttle)


@dataclass(frozen=True)
class EnvelopeSweep:
    """A measured envelope, the derived turn radius, and every trim attempted on the way."""

    airframe: str
    measured: MeasuredEnvelope
    bank_limit_rad: float
    min_turn_radius_m: float
    trials: tuple[Trial, ...]


def trim_throttle(airframe: Airframe, airspeed_mps: float, flight_path_rad: float, altitude_m: float) -> float:
    """Trimmed throttle at this condition, or NaN if JSBSim cannot trim it."""
    fdm = js.create_fdm(airframe.jsbsim_model, airframe.model_dir, 1.0 / 120.0)
    initial = InitialCondition(np.array([0.0, 0.0, altitude_m]), 0.0, flight_path_rad, airspeed_mps)
    js.set_initial_condition(fdm, initial, js.GeodeticReference(), 0.0)
    if airframe.lean_mixture_above_m is not None and altitude_m > airframe.lean_mixture_above_m:
        js.set_mixture(fdm, airframe.lean_mixture)
    try:
        js.trim(fdm, "")
    except TrimError:
        return math.nan
    return js.read_controls(fdm).throttle


def _boundary(trims, inside: float, outside: float, tolerance: float, steps: int = 10) -> float:
    """The edge of the trimmable interval that contains ``inside``, towards ``outside``.

    JSBSim's trim success is not monotonic near a boundary (c172p at 50 m/s trims at 7.8 deg and
    8.35 deg but not at 7.85 deg), so first scan out from ``inside`` in ``steps`` equal steps to the
    first failure, then bisect between it and the last success: the result is the conservative,
    contiguous boundary, to within ``tolerance``.
    """
    if not trims(inside):
        raise TrimError(f"the sweep's starting point {inside:g} does not trim")
    step = (outside - inside) / steps
    for k in range(1, steps + 1):
        if not trims(inside + k * step):
            outside = inside + k * step
            break
    else:
        return outside
    inside = outside - step
    while abs(outside - inside) > tolerance:
        middle = 0.5 * (inside + outside)
        if trims(middle):
            inside = middle
        else:
            outside = middle
    return inside


def measure_envelope(
    airframe: Airframe,
    *,
    altitude_m: float,
    speed_tolerance_mps: float = 0.1,
    angle_tolerance_rad: float = math.radians(0.05),
) -> EnvelopeSweep:
    """Sweep JSBSim trims at ``altitude_m``; coarser tolerances make a cheaper sweep."""
    trials: list[Trial] = []

    def trims(airspeed_mps: float, flight_path_rad: float) -> bool:
        throttle = trim_throttle(airframe, airspeed_mps, flight_path_rad, altitude_m)
        trials.append(Trial(airspeed_mps, flight_path_rad, throttle))
        return math.isfinite(throttle)

    cruise = airframe.margins.cruise_speed_mps
    cruise_throttle = trim_throttle(airframe, cruise, 0.0, altitude_m)
    if not math.isfinite(cruise_throttle):
        raise TrimError(f"{airframe.name} does not trim level at its cruise speed {cruise:g} m/s at {altitude_m:g} m")
    trials.append(Trial(cruise, 0.0, cruise_throttle))
    stall = _boundary(lambda v: trims(v, 0.0), cruise, 0.3 * cruise, speed_tolerance_mps, steps=14)
    vmax = _boundary(lambda v: trims(v, 0.0), cruise, 2.0 * cruise, speed_tolerance_mps, steps=20)
    climb = _boundary(lambda g: trims(cruise, g), 0.0, math.radians(30.0), angle_tolerance_rad, steps=30)
    descent = -_boundary(lambda g: trims(cruise, g), 0.0, math.radians(-30.0), angle_tolerance_rad, steps=30)
    bank = airframe.margins.bank_limit_rad
    return EnvelopeSweep(
        airframe=airframe.name,
        measured=MeasuredEnvelope(
            altitude_m=float(altitude_m),
            stall_speed_mps=stall,
            max_speed_mps=vmax,
            cruise_speed_mps=cruise,
            cruise_throttle=cruise_throttle,
            max_climb_rad=climb,
            max_descent_rad=descent,
        ),
        bank_limit_rad=bank,
        min_turn_radius_m=cruise * cruise / (GRAVITY_MPS2 * math.tan(bank)),
        trials=tuple(trials),
    )
