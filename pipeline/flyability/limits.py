"""Flight limits shared by the planner's fitness and the checker (one object feeds both)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aircraft.airframe import load_airframe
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
        return out

    def at_altitudes(self, name: str, altitude_m) -> np.ndarray:
        """The limit ``name`` (a field of this class) at each altitude of ``altitude_m``."""
        if self.along is not None and name in ALTITUDE_QUANTITIES:
            return self.along.at(name, altitude_m)
        return np.full(np.shape(altitude_m), float(getattr(self, name)))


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
    return resolve_limits(scenario.limits, envelope, file=scenario.source, table=table)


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
    )
