"""Measure an airframe's flight envelope from JSBSim trims (no margins applied), at one altitude or over altitude.

Each quantity is the edge of the interval of conditions JSBSim can trim (``do_trim(1)`` in free
air, a fresh model per trial, so a failed trim cannot poison the next one), found by a scan out
from cruise and bisection (:func:`_boundary`):

* stall speed: the lowest airspeed that trims in level flight;
* max speed: the highest airspeed that trims in level flight (throttle <= 1);
* max sustained climb: the steepest flight-path angle that trims at the flight speed (throttle <= 1);
* steepest steady descent: the steepest negative flight-path angle that trims there (throttle >= 0);
* flight speed: the design cruise speed, or ``min_speed_factor`` x stall where that is faster
  (:func:`aircraft.airframe.flight_speed_mps`): climb and descent are measured at the speed flown;
* cruise: the airframe's design cruise speed, with the level-flight trim throttle there;
* min turn radius at the bank limit, R = V^2 / (g tan phi_max), which holds in a coordinated turn.

Over altitude (:func:`measure_envelope_table`): the **service ceiling** is the highest altitude
where the aircraft still climbs at 100 ft/min (0.508 m/s) at cruise speed, i.e. where a trim at
cruise with flight-path angle asin(0.508 / V) succeeds (:func:`service_ceiling`, a scan up from
sea level and bisection); the table runs from sea level to it and stops early at the first level
where level flight at cruise no longer trims.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from aircraft import jsbsim_adapter as js
from aircraft.airframe import Airframe, MeasuredEnvelope, MeasuredTable, flight_speed_mps
from aircraft.types import GRAVITY_MPS2, InitialCondition, TrimError

SERVICE_CEILING_CLIMB_MPS = 100.0 * js.FT_M / 60.0  # 100 ft/min, the usual definition of a service ceiling
CEILING_CAP_M = 8000.0  # the search goes no higher: an airframe still climbing there is reported at the cap
TABLE_STEP_M = 500.0  # default table levels: sea level, every 500 m below the ceiling, the ceiling
MIN_TABLE_LEVELS = 6

Progress = Callable[[str], None]  # the sweep reports each finished step here; library code does not print


@dataclass(frozen=True)
class Trial:
    """One trim attempt: the condition and the trimmed throttle (NaN if the trim failed)."""

    airspeed_mps: float
    flight_path_rad: float
    throttle: float
    altitude_m: float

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


# Trims are of free flight: the terrain sits this far below the aircraft. With the terrain at sea level
# a trim at 0 m puts the wheels on the ground, and JSBSim's full trim fails for both airframes.
FREE_AIR_TERRAIN_BELOW_M = 1000.0


def trim_throttle(airframe: Airframe, airspeed_mps: float, flight_path_rad: float, altitude_m: float) -> float:
    """Trimmed throttle at this condition in free air, or NaN if JSBSim cannot trim it."""
    fdm = js.create_fdm(airframe.jsbsim_model, airframe.model_dir, 1.0 / 120.0)
    initial = InitialCondition(np.array([0.0, 0.0, altitude_m]), 0.0, flight_path_rad, airspeed_mps)
    js.set_initial_condition(fdm, initial, js.GeodeticReference(), altitude_m - FREE_AIR_TERRAIN_BELOW_M)
    if airframe.lean_mixture_above_m is not None and altitude_m > airframe.lean_mixture_above_m:
        js.set_mixture(fdm, airframe.lean_mixture)
    try:
        js.trim(fdm, "")
    except TrimError:
        return math.nan
    return js.read_controls(fdm).throttle


def _trial(airframe: Airframe, airspeed_mps: float, flight_path_rad: float, altitude_m: float) -> Trial:
    return Trial(airspeed_mps, flight_path_rad, trim_throttle(airframe, airspeed_mps, flight_path_rad, altitude_m), float(altitude_m))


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
    """Sweep JSBSim trims at ``altitude_m``; coarser tolerances make a cheaper sweep.

    :class:`TrimError` if level flight at the cruise speed does not trim there. The max-speed scan
    reaches 2.5 x cruise in steps of 0.05 x cruise (the aerosonde's max level speed passes 2 x
    cruise near 8 km).
    """
    trials: list[Trial] = []

    def trims(airspeed_mps: float, flight_path_rad: float) -> bool:
        trials.append(_trial(airframe, airspeed_mps, flight_path_rad, altitude_m))
        return trials[-1].trimmed

    cruise = airframe.margins.cruise_speed_mps
    if not trims(cruise, 0.0):
        raise TrimError(f"{airframe.name} does not trim level at its cruise speed {cruise:g} m/s at {altitude_m:g} m")
    cruise_throttle = trials[-1].throttle
    stall = _boundary(lambda v: trims(v, 0.0), cruise, 0.3 * cruise, speed_tolerance_mps, steps=14)
    vmax = _boundary(lambda v: trims(v, 0.0), cruise, 2.5 * cruise, speed_tolerance_mps, steps=30)
    flight = flight_speed_mps(stall, airframe.margins)
    climb = _boundary(lambda g: trims(flight, g), 0.0, math.radians(30.0), angle_tolerance_rad, steps=30)
    descent = -_boundary(lambda g: trims(flight, g), 0.0, math.radians(-30.0), angle_tolerance_rad, steps=30)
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
            flight_speed_mps=flight,
        ),
        bank_limit_rad=bank,
        min_turn_radius_m=cruise * cruise / (GRAVITY_MPS2 * math.tan(bank)),
        trials=tuple(trials),
    )


@dataclass(frozen=True)
class CeilingSearch:
    """The service ceiling and how it was found.

    ``capped``: the climb criterion still held at ``cap_m``, so the true ceiling is higher and
    ``service_ceiling_m`` is the cap. ``flight_path_rad`` is asin(climb rate / cruise speed).
    """

    service_ceiling_m: float
    capped: bool
    cap_m: float
    climb_rate_mps: float
    flight_path_rad: float
    tolerance_m: float
    trials: tuple[Trial, ...]


def service_ceiling(
    airframe: Airframe,
    *,
    climb_rate_mps: float = SERVICE_CEILING_CLIMB_MPS,
    cap_m: float = CEILING_CAP_M,
    tolerance_m: float = 25.0,
) -> CeilingSearch:
    """The highest altitude at which a climb of ``climb_rate_mps`` at cruise speed trims, to ``tolerance_m``.

    Scans up from sea level in 16 steps to ``cap_m`` to the first failure, then bisects between it
    and the last success (:func:`_boundary`; trim success need not be monotonic in altitude, so
    the result is the top of the contiguous climbing band that starts at sea level).
    """
    cruise = airframe.margins.cruise_speed_mps
    gamma = math.asin(climb_rate_mps / cruise)
    trials: list[Trial] = []

    def climbs(altitude_m: float) -> bool:
        trials.append(_trial(airframe, cruise, gamma, altitude_m))
        return trials[-1].trimmed

    ceiling = _boundary(climbs, 0.0, cap_m, tolerance_m, steps=16)
    return CeilingSearch(
        service_ceiling_m=ceiling,
        capped=ceiling >= cap_m,
        cap_m=cap_m,
        climb_rate_mps=climb_rate_mps,
        flight_path_rad=gamma,
        tolerance_m=tolerance_m,
        trials=tuple(trials),
    )


def default_altitudes_m(service_ceiling_m: float, step_m: float = TABLE_STEP_M) -> tuple[float, ...]:
    """Sea level, every ``step_m`` below the ceiling, and the ceiling itself: at least :data:`MIN_TABLE_LEVELS`.

    A low ceiling shrinks the step to keep that many levels. A grid level closer than a quarter step
    below the ceiling is dropped: it adds a trim sweep and nothing its neighbours would not give.
    """
    step_m = min(step_m, service_ceiling_m / (MIN_TABLE_LEVELS - 1))
    count = math.floor((service_ceiling_m - 0.25 * step_m) / step_m)
    return tuple(k * step_m for k in range(count + 1)) + (float(service_ceiling_m),)


@dataclass(frozen=True)
class EnvelopeTableSweep:
    """The envelope measured over altitude: one :class:`EnvelopeSweep` per level that trimmed.

    ``untrimmed_altitudes_m``: requested levels at or above the first one where level flight at
    cruise no longer trims (the table stops there).
    """

    airframe: str
    levels: tuple[EnvelopeSweep, ...]
    ceiling: CeilingSearch
    untrimmed_altitudes_m: tuple[float, ...]

    @property
    def service_ceiling_m(self) -> float:
        return self.ceiling.service_ceiling_m

    @property
    def measured(self) -> tuple[MeasuredEnvelope, ...]:
        return tuple(level.measured for level in self.levels)

    @property
    def measured_table(self) -> MeasuredTable:
        """The raw table as an airframe file ships it."""
        return MeasuredTable(levels=self.measured, service_ceiling_m=self.service_ceiling_m)

    @property
    def trials(self) -> tuple[Trial, ...]:
        """Every trim attempted: the ceiling search first, then the levels in ascending order."""
        return self.ceiling.trials + tuple(t for level in self.levels for t in level.trials)


def measure_envelope_table(
    airframe: Airframe,
    altitudes_m: Sequence[float] | None = None,
    *,
    speed_tolerance_mps: float = 0.1,
    angle_tolerance_rad: float = math.radians(0.05),
    ceiling_cap_m: float = CEILING_CAP_M,
    ceiling_tolerance_m: float = 25.0,
    progress: Progress | None = None,
) -> EnvelopeTableSweep:
    """Find the service ceiling, then sweep :func:`measure_envelope` at each level, ascending.

    ``altitudes_m`` None: :func:`default_altitudes_m` of the ceiling (sea level to the ceiling).
    The table stops at the first level where level flight at cruise does not trim; fewer than two
    levels left is a :class:`TrimError`. ``progress`` receives one line per finished step.
    """
    report = progress or (lambda line: None)
    ceiling = service_ceiling(airframe, cap_m=ceiling_cap_m, tolerance_m=ceiling_tolerance_m)
    report(f"{airframe.name}: service ceiling {ceiling.service_ceiling_m:.0f} m"
           f"{' (the search cap: still climbing there)' if ceiling.capped else ''} from {len(ceiling.trials)} trims")
    wanted = sorted(float(h) for h in (default_altitudes_m(ceiling.service_ceiling_m) if altitudes_m is None else altitudes_m))
    levels: list[EnvelopeSweep] = []
    for index, altitude_m in enumerate(wanted):
        try:
            sweep = measure_envelope(airframe, altitude_m=altitude_m, speed_tolerance_mps=speed_tolerance_mps,
                                     angle_tolerance_rad=angle_tolerance_rad)
        except TrimError:
            report(f"{airframe.name}: {altitude_m:.0f} m: no level trim at cruise; the table stops below")
            untrimmed = tuple(wanted[index:])
            break
        levels.append(sweep)
        report(_level_line(airframe.name, index, len(wanted), sweep))
    else:
        untrimmed = ()
    if len(levels) < 2:
        raise TrimError(f"{airframe.name}: fewer than two of the altitudes {wanted} trim level at cruise")
    return EnvelopeTableSweep(airframe=airframe.name, levels=tuple(levels), ceiling=ceiling, untrimmed_altitudes_m=untrimmed)


def _level_line(name: str, index: int, count: int, sweep: EnvelopeSweep) -> str:
    m = sweep.measured
    return (f"{name}: level {index + 1}/{count} at {m.altitude_m:.0f} m: stall {m.stall_speed_mps:.2f} m/s, "
            f"max {m.max_speed_mps:.2f} m/s, climb {math.degrees(m.max_climb_rad):.2f} deg, "
            f"descent {math.degrees(m.max_descent_rad):.2f} deg at {m.flight_speed_mps:.1f} m/s ({len(sweep.trials)} trims)")
