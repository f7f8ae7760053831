"""Flight limits shared by the planner's fitness and the checker (one object feeds both)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from aircraft.airframe import load_airframe
from flightworthy.geodesy import GRAVITY_MPS2
from pipeline.config.air import scenario_wind_mps
from pipeline.config.scenario import Scenario
from pipeline.errors import ConfigError
from pipeline.flyability.kinds import kinds
from planners.altitude_limits import QUANTITIES, AltitudeLimits
from planners.fitness import PaperFitness
from planners.fitness_aircraft import AircraftFitness
from planners.path import SplineBasis
from planners.resolution import SAG_TOLERANCE_M

DEFAULT_PLANNING_MARGIN = 0.9


@dataclass(frozen=True)
class Limits:
    """Curvature, climb, descent and clearance limits in scenario units (m, rad).

    ``mode`` is ``"paper"`` (the IPSO paper's kappa_max = 0.5 and theta_max = pi/3 in scenario units,
    zero clearance) or ``"aircraft"`` (taken from an airframe's envelope, see :func:`resolve_limits`).

    ``planning_margin`` (aircraft mode): the planner plans to this fraction of the curvature, climb
    and descent limits and to the clearance divided by it; checkers judge by the limits themselves
    (a path tracked at exactly its limit overshoots it slightly). Paper mode: 1 (the paper's fitness).
    """

    mode: str
    max_curvature_per_m: float
    max_climb_rad: float
    max_descent_rad: float  # magnitude, positive
    min_clearance_m: float
    planning_margin: float = DEFAULT_PLANNING_MARGIN
    # the corridor around the plan a flight must stay in (the airframe's, or [limits] overrides); inf: none
    max_lateral_deviation_m: float = math.inf
    max_vertical_deviation_m: float = math.inf
    # aircraft mode: the curvature, climb and descent limits by altitude (the scalars above are then
    # the airframe's reference altitude's, for reports); None: the scalars hold everywhere
    along: AltitudeLimits | None = None
    # what a flight is judged by beyond the geometry (aircraft_limits; inf / 0: not judged): the bank limit,
    # and the stall and the maximum level speed, by altitude in ``speeds``
    max_bank_rad: float = math.inf
    min_airspeed_mps: float = 0.0
    max_airspeed_mps: float = math.inf
    speeds: SpeedLimits | None = None
    basis: str = "planning"  # "planning": the limits a plan is judged by; "aircraft": the airframe's own (a flight's)

    def to_dict(self) -> dict:
        """The limits as path.json and report.json record them (SI units, radians)."""
        out = {
            "mode": self.mode,
            "max_curvature_per_m": self.max_curvature_per_m,
            "min_turn_radius_m": 1.0 / self.max_curvature_per_m if self.max_curvature_per_m > 0 else None,
            "max_climb_rad": self.max_climb_rad,
            "max_descent_rad": self.max_descent_rad,
            "min_clearance_m": self.min_clearance_m,
            "planning_margin": self.planning_margin,
            "max_lateral_deviation_m": self.max_lateral_deviation_m if math.isfinite(self.max_lateral_deviation_m) else None,
            "max_vertical_deviation_m": self.max_vertical_deviation_m if math.isfinite(self.max_vertical_deviation_m) else None,
        }
        for kind in kinds():  # a kind whose limit is its own, not a field here (pipeline.flyability.kinds)
            if not hasattr(self, kind.limit):
                out[kind.limit] = kind.default_limit if math.isfinite(kind.default_limit) else None
        if self.along is not None:
            out["by_altitude"] = {"altitude_m": self.along.altitude_m.tolist(),
                                  **{name: getattr(self.along, name).tolist() for name in ALTITUDE_QUANTITIES}}
        if self.basis != "planning":
            out["basis"] = self.basis
            out["max_bank_rad"] = self.max_bank_rad if math.isfinite(self.max_bank_rad) else None
            out["min_airspeed_mps"] = self.min_airspeed_mps
            out["max_airspeed_mps"] = self.max_airspeed_mps if math.isfinite(self.max_airspeed_mps) else None
            if self.speeds is not None:
                out["by_altitude"] = {**out.get("by_altitude", {"altitude_m": self.speeds.altitude_m.tolist()}),
                                      "min_airspeed_mps": self.speeds.min_airspeed_mps.tolist(),
                                      "max_airspeed_mps": self.speeds.max_airspeed_mps.tolist()}
        return out

    def at_altitudes(self, name: str, altitude_m) -> np.ndarray:
        """The limit ``name`` (a field of this class) at each altitude of ``altitude_m``."""
        if self.along is not None and name in ALTITUDE_QUANTITIES:
            return self.along.at(name, altitude_m)
        if self.speeds is not None and name in SpeedLimits.QUANTITIES:
            return self.speeds.at(name, altitude_m)
        return np.full(np.shape(altitude_m), float(getattr(self, name)))


@dataclass(frozen=True)
class SpeedLimits:
    """The stall speed, the maximum level speed and the flight speed (true airspeed, m/s) at ascending altitudes, no margins."""

    altitude_m: np.ndarray
    min_airspeed_mps: np.ndarray
    max_airspeed_mps: np.ndarray
    flight_speed_mps: np.ndarray  # the speed the sweep measured the climb and descent at (the energy climb's reference)
    QUANTITIES = ("min_airspeed_mps", "max_airspeed_mps", "flight_speed_mps")

    def at(self, name: str, altitude_m) -> np.ndarray:
        return np.interp(altitude_m, self.altitude_m, getattr(self, name))


PAPER_LIMITS = Limits(
    mode="paper",
    max_curvature_per_m=0.5,
    max_climb_rad=math.pi / 3,
    max_descent_rad=math.pi / 3,
    min_clearance_m=0.0,
    planning_margin=1.0,
)


# --- resolution from a scenario's [limits] section (docs/algorithms.md, "Limits and aircraft-mode planning") ---

LIMIT_KEYS = ("max_curvature_per_m", "max_climb_rad", "max_descent_rad", "min_clearance_m")
CORRIDOR_KEYS = ("max_lateral_deviation_m", "max_vertical_deviation_m")
ALTITUDE_QUANTITIES = QUANTITIES  # the limits that vary with altitude


def resolve_limits(limits_config, envelope=None, *, file: str | None = None, table=None) -> Limits:
    """The :class:`Limits` of a scenario's ``[limits]`` section (a ``pipeline.config.scenario.LimitsConfig``).

    * ``mode = "paper"``: :data:`PAPER_LIMITS` (kappa_max = 0.5, theta_max = pi/3 for climb and
      descent, zero clearance), in scenario units;
    * ``mode = "aircraft"``: from the airframe's :class:`aircraft.types.Envelope` (``envelope``,
      required): ``1 / min_turn_radius_m``, ``max_climb_rad``, ``max_descent_rad``, ``min_clearance_m``;
    * ``table`` (aircraft mode, optional): the airframe's :class:`aircraft.types.EnvelopeTable`; the
      curvature, climb and descent limits then vary with altitude (``Limits.along``);
    * any field of the config that is not ``None`` overrides the mode's value (at every altitude);
    * the corridor around the plan: the envelope's, or the config's overrides;
    * ``planning_margin``: :data:`DEFAULT_PLANNING_MARGIN` in aircraft mode unless set (in ``(0, 1]``);
      the paper mode plans with the paper's fitness and has none (setting it there is an error).
    """
    mode = getattr(limits_config, "mode", "paper")
    if mode == "paper":
        base = {key: getattr(PAPER_LIMITS, key) for key in LIMIT_KEYS}
    elif mode == "aircraft":
        if envelope is None:
            raise ConfigError("[limits] mode = 'aircraft' needs an airframe envelope ([aircraft] name)", file=file, key="limits.mode")
        base = {
            "max_curvature_per_m": float(envelope.max_curvature_per_m),
            "max_climb_rad": float(envelope.max_climb_rad),
            "max_descent_rad": float(envelope.max_descent_rad),
            "min_clearance_m": float(envelope.min_clearance_m),
            "max_lateral_deviation_m": float(envelope.max_lateral_deviation_m),
            "max_vertical_deviation_m": float(envelope.max_vertical_deviation_m),
        }
    else:
        raise ConfigError(f"[limits] mode must be 'paper' or 'aircraft', got {mode!r}", file=file, key="limits.mode")
    for key in (*LIMIT_KEYS, *CORRIDOR_KEYS):
        value = getattr(limits_config, key, None)
        if value is not None:
            base[key] = float(value)
    for key in LIMIT_KEYS[:3]:
        if not (math.isfinite(base[key]) and base[key] > 0):
            raise ConfigError(f"[limits] {key} must be positive, got {base[key]}", file=file, key=f"limits.{key}")
    if not (math.isfinite(base["min_clearance_m"]) and base["min_clearance_m"] >= 0):
        raise ConfigError(f"[limits] min_clearance_m must be >= 0, got {base['min_clearance_m']}", file=file, key="limits.min_clearance_m")
    along = altitude_limits(table, limits_config) if mode == "aircraft" and table is not None else None
    return Limits(mode=mode, **base, planning_margin=_planning_margin(limits_config, mode, file), along=along)


def altitude_limits(table, limits_config=None) -> AltitudeLimits:
    """The curvature, climb and descent limits of an envelope table by altitude; a quantity the
    scenario overrides is that constant at every altitude."""
    along = AltitudeLimits(
        altitude_m=table.altitude_m,
        max_curvature_per_m=1.0 / np.asarray(table.min_turn_radius_m, dtype=float),
        max_climb_rad=table.max_climb_rad,
        max_descent_rad=table.max_descent_rad,
    )
    for key in ALTITUDE_QUANTITIES:
        value = getattr(limits_config, key, None)
        if value is not None:
            along = along.with_constant(key, value)
    return along


def _planning_margin(limits_config, mode: str, file: str | None) -> float:
    margin = getattr(limits_config, "planning_margin", None)
    if mode == "paper":
        if margin is not None:
            raise ConfigError("[limits] planning_margin applies to mode = 'aircraft' only (paper mode is the paper's fitness)",
                              file=file, key="limits.planning_margin")
        return 1.0
    margin = DEFAULT_PLANNING_MARGIN if margin is None else float(margin)
    if not (math.isfinite(margin) and 0 < margin <= 1):
        raise ConfigError(f"[limits] planning_margin must be in (0, 1], got {margin}", file=file, key="limits.planning_margin")
    return margin


def scenario_limits(scenario: Scenario) -> Limits:
    """:func:`resolve_limits` for a scenario, loading the airframe's envelope in aircraft mode."""
    envelope = table = None
    if scenario.limits.mode == "aircraft":
        try:
            airframe = load_airframe(scenario.aircraft.name)
        except ValueError as error:  # unknown airframe or malformed airframe file
            raise ConfigError(f"[aircraft] name: {error}", file=scenario.source, key="aircraft.name") from None
        envelope, table = airframe.envelope, airframe.envelope_table
    limits = resolve_limits(scenario.limits, envelope, file=scenario.source, table=table)
    if scenario.limits.mode != "aircraft" or limits.along is None:
        return limits
    return with_turbulence_reserve(limits, airframe, scenario.wind.turbulence, scenario.limits)


def climb_reserve_mps(turbulence: str, altitude_m) -> np.ndarray:
    """The climb rate a plan leaves unused in ``turbulence`` at each altitude (m/s; 0 in calm air):
    :data:`CLIMB_RESERVE_MPS` interpolated in altitude above sea level, clamped at its ends."""
    return np.interp(altitude_m, CLIMB_RESERVE_ALTITUDES_M, CLIMB_RESERVE_MPS[turbulence])


def with_turbulence_reserve(limits: Limits, airframe, turbulence: str, overrides=None) -> Limits:
    """``limits`` with the planned climb and descent lowered so that the airframe keeps, above what a plan
    asks, the climb rate a sustained downdraft (an updraft in a descent) takes in ``turbulence``
    (docs/algorithms.md, "Margins for the flight"): at each level of the table the planned rate is at most
    the airframe's own rate there (the measured sweep, no factors) less :func:`climb_reserve_mps`; never
    below a tenth of a degree. A limit the scenario sets itself is kept as it is."""
    if turbulence == "none":
        return limits
    along, table, margin = limits.along, airframe.measured_table, limits.planning_margin
    speed = np.interp(along.altitude_m, table.altitude_m, table.values("flight_speed_mps"))
    reserve = climb_reserve_mps(turbulence, along.altitude_m)
    lowered = {}
    for key, raw in (("max_climb_rad", "max_climb_rad"), ("max_descent_rad", "max_descent_rad")):
        if getattr(overrides, key, None) is not None:
            continue
        capability = np.interp(along.altitude_m, table.altitude_m, table.values(raw))
        rate = np.maximum(speed * np.sin(capability) - reserve, speed * np.sin(RESERVE_FLOOR_RAD))
        # the planners fly margin x the limit: the limit is the reserve's angle over the margin
        lowered[key] = np.minimum(getattr(along, key), np.arcsin(np.minimum(rate / speed, 1.0)) / margin)
    if not lowered:
        return limits
    along = AltitudeLimits(along.altitude_m, along.max_curvature_per_m, lowered.get("max_climb_rad", along.max_climb_rad),
                           lowered.get("max_descent_rad", along.max_descent_rad))
    reference = airframe.measured.altitude_m
    return dataclasses.replace(limits, along=along, **{key: float(np.interp(reference, along.altitude_m, getattr(along, key)))
                                                       for key in lowered})


def judging_limits(scenario: Scenario) -> Limits:
    """The limits a report judges flyability by: always the airframe's.

    In aircraft mode these are the scenario's limits (overrides included), the same object the
    planner used. In paper mode the planner's limits are the paper's (kappa_max = 0.5 per scenario
    unit, theta_max = pi/3, no clearance), which say nothing about an aircraft; the report then
    judges by the scenario airframe's envelope (the paper-mode overrides are in the planner's
    units and are not applied) and records the planner's limits beside them.
    """
    if scenario.limits.mode == "aircraft":
        return scenario_limits(scenario)
    try:
        airframe = load_airframe(scenario.aircraft.name)
    except ValueError as error:
        raise ConfigError(f"[aircraft] name: {error}", file=scenario.source, key="aircraft.name") from None
    return resolve_limits(dataclasses.replace(scenario.limits, mode="aircraft", max_curvature_per_m=None,
                                              max_climb_rad=None, max_descent_rad=None, min_clearance_m=None),
                          airframe.envelope, file=scenario.source, table=airframe.envelope_table)


def aircraft_limits(scenario: Scenario, planning: Limits | None = None) -> Limits:
    """What a flight is judged by: the airframe's own capability at each altitude, without the planning
    margins (docs/flyability.md, "The flight in the air mass").

    From the airframe's measured sweep (``[envelope_table]``, no factors): the sustained climb at the
    flight speed with the excess power of the best-rate speed (:data:`BEST_RATE_EXCESS`: the energy
    climb reads any speed's excess power at the flight speed), the steepest steady descent there, the
    stall speed and the maximum level speed; the turn
    at the full bank limit (``bank_limit_deg``, the autopilot's clamp, not the planning bank) at the
    flight speed, ``g tan(bank) / V^2``; the bank limit itself. The clearance and the corridor are the
    planning limits' (``planning``, default :func:`judging_limits`'s rule: the
    scenario's in aircraft mode), and so is any limit the scenario overrides in aircraft mode."""
    try:
        airframe = load_airframe(scenario.aircraft.name)
    except ValueError as error:
        raise ConfigError(f"[aircraft] name: {error}", file=scenario.source, key="aircraft.name") from None
    if planning is None:
        planning = judging_limits(scenario)
    table, bank = airframe.measured_table, airframe.margins.bank_limit_rad
    speed = table.values("flight_speed_mps")
    curvature = GRAVITY_MPS2 * math.tan(bank) / speed**2
    climb = np.arcsin(np.minimum(BEST_RATE_EXCESS * np.sin(table.values("max_climb_rad")), 1.0))
    along = AltitudeLimits(altitude_m=table.altitude_m, max_curvature_per_m=curvature,
                           max_climb_rad=climb, max_descent_rad=table.values("max_descent_rad"))
    overrides = scenario.limits if scenario.limits.mode == "aircraft" else None
    for key in ALTITUDE_QUANTITIES:
        value = getattr(overrides, key, None)
        if value is not None:
            along = along.with_constant(key, value)
    speeds = SpeedLimits(table.altitude_m, table.values("stall_speed_mps"), table.values("max_speed_mps"), speed)
    reference = airframe.measured
    return Limits(
        mode="aircraft", planning_margin=1.0, basis="aircraft", along=along, speeds=speeds, max_bank_rad=bank,
        max_curvature_per_m=float(np.interp(reference.altitude_m, along.altitude_m, along.max_curvature_per_m)),
        max_climb_rad=float(np.interp(reference.altitude_m, along.altitude_m, along.max_climb_rad)),
        max_descent_rad=float(np.interp(reference.altitude_m, along.altitude_m, along.max_descent_rad)),
        min_clearance_m=planning.min_clearance_m, max_lateral_deviation_m=planning.max_lateral_deviation_m,
        max_vertical_deviation_m=planning.max_vertical_deviation_m,
        min_airspeed_mps=reference.stall_speed_mps, max_airspeed_mps=reference.max_speed_mps,
    )


# The climb a plan leaves for turbulence: the 99th percentile of the downdraft averaged over 10 s in JSBSim's
# Milspec turbulence, the larger of the two airframes', by altitude above sea level (JSBSim sets the gusts'
# intensity by it), rounded up to 0.1 m/s (python -m bench.bench_turbulence_reserve, 2026-12-24)
CLIMB_RESERVE_ALTITUDES_M = (150.0, 300.0, 600.0, 1000.0, 1500.0, 2500.0, 4000.0)
CLIMB_RESERVE_MPS = {
    "none": (0.0,) * 7,
    "light": (1.0, 1.2, 3.8, 4.1, 4.1, 3.7, 2.9),
    "moderate": (2.1, 2.5, 5.4, 6.0, 6.1, 5.8, 4.9),
    "severe": (3.2, 3.8, 12.3, 10.7, 10.9, 11.1, 10.5),
}
RESERVE_FLOOR_RAD = math.radians(0.1)
# the excess power at the best-rate speed over that at the speed the sweep measured the climb at: up to 1.032
# (python -m bench.bench_excess_power, 2026-12-24: aerosonde at sea level, c172p at 1 km), rounded up
BEST_RATE_EXCESS = 1.035
# the energy window: this many of the airframe's airspeed time constants (docs/flyability.md, "The flight in the
# air mass"). Measured (python -m bench.bench_energy_window, 2026-12-24; docs/performance.md, "The energy window"):
# honest climbs and descents at the planning limit in light and moderate turbulence were judged clean in 152 of
# 160 flights at 4, 157 at 6, 159 at 8; every too-steep one NOT FLYABLE at every window (its vertical deviation)
ENERGY_WINDOW_TIME_CONSTANTS = 6.0


def energy_window_s(scenario: Scenario) -> float:
    """The window a flight's climb through the air is read over: ENERGY_WINDOW_TIME_CONSTANTS times the
    airframe's airspeed time constant (its energy's: the throttle changes the total energy that fast)."""
    try:
        airframe = load_airframe(scenario.aircraft.name)
    except ValueError as error:
        raise ConfigError(f"[aircraft] name: {error}", file=scenario.source, key="aircraft.name") from None
    return ENERGY_WINDOW_TIME_CONSTANTS * airframe.time_constants.airspeed_s


def flight_margins(scenario: Scenario, limits: Limits) -> tuple[float, float]:
    """The margins a plan keeps for the flight that will follow it, metres (docs/algorithms.md, "Margins
    for the flight"): vertical, above the clearance and below the ceiling: the airframe's measured vertical
    tracking error in the scenario's turbulence (its ``[tracking]`` table) plus the 0.25 m a written
    polyline may lie off its curve (:data:`planners.resolution.SAG_TOLERANCE_M`); lateral, inside the
    map's edge: the corridor around the plan or the measured lateral tracking error, whichever is wider.
    Paper mode keeps none (the paper's fitness)."""
    if limits.mode != "aircraft":
        return 0.0, 0.0
    tracking = load_airframe(scenario.aircraft.name).tracking
    turbulence = scenario.wind.turbulence
    vertical = tracking.vertical_error_m(turbulence) + SAG_TOLERANCE_M
    corridor = limits.max_lateral_deviation_m if math.isfinite(limits.max_lateral_deviation_m) else 0.0
    return vertical, max(corridor, tracking.lateral_error_m(turbulence))


def planning_airspeed_mps(scenario: Scenario) -> float:
    """The airspeed plans are timed and refined at through the wind: the airframe's cruise speed."""
    try:
        return float(load_airframe(scenario.aircraft.name).envelope.cruise_speed_mps)
    except ValueError as error:
        raise ConfigError(f"[aircraft] name: {error}", file=scenario.source, key="aircraft.name") from None


def make_fitness(scenario: Scenario, limits: Limits, basis=None):
    """The planner's fitness: the paper's in paper mode, the scale-free aircraft fitness otherwise.

    Paper mode uses the paper's formula with ``limits.max_curvature_per_m`` and
    ``limits.max_climb_rad`` as kappa_max and theta_max (its climb penalty is symmetric, and it has
    no clearance). Aircraft mode: :class:`planners.fitness_aircraft.AircraftFitness` with the
    limits, ``limits.planning_margin``, the margins for the flight (:func:`flight_margins`) and the
    scenario's ``ceiling_m`` (the map's edge and the ceiling bound the airspace). ``basis`` defaults to the scenario's ``[planner] waypoints`` and
    ``samples``.
    """
    if basis is None:
        basis = SplineBasis(scenario.planner.waypoints, scenario.planner.samples)
    if limits.mode == "paper":
        return PaperFitness(
            scenario.terrain, scenario.start_m, scenario.goal_m, basis,
            kappa_max=limits.max_curvature_per_m, theta_max_rad=limits.max_climb_rad,
            curvature_reading=scenario.fitness.curvature_reading,
        )
    vertical_m, lateral_m = flight_margins(scenario, limits)
    return AircraftFitness(
        scenario.terrain, scenario.start_m, scenario.goal_m, basis,
        max_curvature_per_m=limits.max_curvature_per_m,
        max_climb_rad=limits.max_climb_rad,
        max_descent_rad=limits.max_descent_rad,
        min_clearance_m=limits.min_clearance_m,
        ceiling_m=float(scenario.ceiling_m),
        planning_margin=limits.planning_margin,
        altitude_limits=limits.along,
        vertical_margin_m=vertical_m,
        lateral_inset_m=lateral_m,
        wind_mps=scenario_wind_mps(scenario) or (0.0, 0.0, 0.0),
        airspeed_mps=planning_airspeed_mps(scenario),
    )
