"""The one table of violation kinds: what the checker measures, and how every output shows it.

Each :class:`ViolationKind` says which per-sample series of a check it judges (an attribute of
:class:`~pipeline.flyability.checker.CheckResult`, with a sign), which field of
:class:`~pipeline.flyability.limits.Limits` bounds it and in which direction, which sources it
applies to (the corridor around the plan means nothing for the plan itself), its units in
``report.json`` and for people, the words of a reason and of a diagnosis, and its colour and
marker in plots. The checker, the verdict's reasons and diagnosis, the batch summary's columns,
the report tables and the plots all read this table, so a new kind is one row here plus the
series it reads (docs/architecture.md, "Where to change things").
Imports nothing from the project.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

MAX = "max"  # a value above the limit violates it
MIN = "min"  # a value below the limit violates it
SOURCES: tuple[str, ...] = ("planned", "flown")


# ---------------------------------------------------------------------------------- number words


def metres(value_m: float) -> str:
    """A length as people say it: whole metres from 10 m on, one decimal below."""
    if math.isinf(value_m):
        return "inf"
    return f"{value_m:.0f}" if abs(value_m) >= 10.0 else f"{value_m:.1f}"


def turn_radius_m(curvature_per_m: float) -> float:
    """The turn radius of a curvature (0 for an infinite curvature, inf for a straight line)."""
    if curvature_per_m == 0.0:
        return math.inf
    return 0.0 if math.isinf(curvature_per_m) else 1.0 / curvature_per_m


# ------------------------------------------------------------------ the worst value and its limit
# One function per kind: ``worst`` and ``limit`` in report units (SI, radians), words in display units.


def _turn_words(worst: float, limit: float) -> str:
    return (f"tightest turn radius {metres(turn_radius_m(worst))} m, the airframe needs "
            f"{metres(turn_radius_m(limit))} m (curvature {worst:.3g} > {limit:.3g} 1/m)")


def _climb_words(worst: float, limit: float) -> str:
    return f"steepest climb {math.degrees(worst):.1f} deg, the airframe sustains {math.degrees(limit):.1f} deg"


def _descent_words(worst: float, limit: float) -> str:
    return f"steepest descent {math.degrees(worst):.1f} deg, the airframe allows {math.degrees(limit):.1f} deg"


def _clearance_words(worst: float, limit: float) -> str:
    return f"{worst:.1f} m above ground, {limit:.1f} m required"


def _lateral_words(worst: float, limit: float) -> str:
    return f"up to {metres(worst)} m off laterally (corridor {metres(limit)} m)"


def _vertical_words(worst: float, limit: float) -> str:
    return f"up to {metres(worst)} m off vertically (corridor {metres(limit)} m)"


STRIKE_HEADING = "terrain strike"


def describe_strike(first_strike_t_s: float, worst_m: float, limit_m: float) -> str:
    """A terrain strike in words: when the flight hit the ground first, how deep it went, what was required."""
    return (f"hits the ground at t = {first_strike_t_s:.2f} s, down to {abs(worst_m):.1f} m below ground "
            f"({limit_m:.1f} m above ground required)")


# ----------------------------------------------------------------------------------------- table


@dataclass(frozen=True)
class ViolationKind:
    """One kind of violation. ``series_sign`` turns the stored series into the judged one
    (descent magnitude = -climb angle); ``tolerant`` kinds accept the flown tolerance.

    ``heading`` names the problem in a reason line ("turns too tight: ..."), ``words`` says the
    worst value against its limit (:meth:`describe_worst`), ``asked`` is what a plan with this
    violation asks of the aircraft (the diagnosis: "the planner asked for ..."); ``sources`` are
    the checks the kind applies to.
    """

    name: str
    label: str  # for people: "curvature"
    unit: str  # of ``worst``, ``limit`` and ``margin`` in report.json
    display_unit: str
    display_scale: float  # display value = scale * SI value
    display_format: str  # format spec of a display value
    direction: str  # MAX or MIN
    series: str  # CheckResult attribute holding the per-sample values (None there: not measured)
    series_sign: float
    limit: str  # Limits attribute holding the limit
    tolerant: bool
    colour: str
    marker: str
    heading: str
    words: Callable[[float, float], str]
    asked: str
    sources: tuple[str, ...] = SOURCES

    def values(self, result) -> object:
        """The judged per-sample values of ``result`` (anything with the ``series`` attribute);
        None when ``result`` did not measure the series."""
        values = getattr(result, self.series)
        if values is None or self.series_sign == 1.0:
            return values
        return self.series_sign * values

    def limit_of(self, limits, altitude_m=None):
        """The limit this kind is judged by: the one place the checker reads a limit.

        With ``altitude_m`` (the samples' altitudes) the limit at each sample, from limits that vary
        with altitude (:meth:`pipeline.flyability.limits.Limits.at_altitudes`); else one number.
        """
        if altitude_m is None:
            return float(getattr(limits, self.limit))
        return limits.at_altitudes(self.limit, altitude_m)

    def applies_to(self, source: str) -> bool:
        return source in self.sources

    def display(self, value: float | None) -> float | None:
        """``value`` in the display unit (degrees for angles)."""
        return None if value is None else self.display_scale * value

    def text(self, value: float | None) -> str:
        """``value`` as people read it, in the display unit, without the unit."""
        if value is None:
            return "–"
        shown = self.display(value)
        return "inf" if math.isinf(shown) else format(shown, self.display_format)

    def describe_worst(self, worst: float, limit: float) -> str:
        """The worst value against its limit, in the words and units people use."""
        return self.words(worst, limit)

_DEG = math.degrees(1.0)
KINDS: tuple[ViolationKind, ...] = (
    ViolationKind(
        name="curvature", label="curvature", unit="1/m", display_unit="1/m", display_scale=1.0, display_format=".4g",
        direction=MAX, series="curvature_per_m", series_sign=1.0, limit="max_curvature_per_m", tolerant=True,
        colour="tab:red", marker="X", heading="turns too tight", words=_turn_words,
        asked="turns tighter than the aircraft can fly"),
    ViolationKind(
        name="climb", label="climb angle", unit="rad", display_unit="deg", display_scale=_DEG, display_format=".2f",
        direction=MAX, series="climb_rad", series_sign=1.0, limit="max_climb_rad", tolerant=True,
        colour="tab:orange", marker="^", heading="climbs too steep", words=_climb_words,
        asked="climbs the aircraft cannot sustain"),
    ViolationKind(
        name="descent", label="descent angle", unit="rad", display_unit="deg", display_scale=_DEG, display_format=".2f",
        direction=MAX, series="climb_rad", series_sign=-1.0, limit="max_descent_rad", tolerant=True,
        colour="tab:purple", marker="v", heading="descents too steep", words=_descent_words,
        asked="descents steeper than the aircraft can fly"),
    ViolationKind(
        name="clearance", label="terrain clearance", unit="m", display_unit="m", display_scale=1.0, display_format=".1f",
        direction=MIN, series="clearance_m", series_sign=1.0, limit="min_clearance_m", tolerant=False,
        colour="magenta", marker="s", heading="too close to the terrain", words=_clearance_words,
        asked="less terrain clearance than required"),
    ViolationKind(
        name="lateral_deviation", label="lateral deviation from the plan", unit="m", display_unit="m",
        display_scale=1.0, display_format=".1f", direction=MAX, series="lateral_deviation_m", series_sign=1.0,
        limit="max_lateral_deviation_m", tolerant=False, colour="tab:cyan", marker="D",
        heading="did not follow the plan", words=_lateral_words, asked="", sources=("flown",)),
    ViolationKind(
        name="vertical_deviation", label="vertical deviation from the plan", unit="m", display_unit="m",
        display_scale=1.0, display_format=".1f", direction=MAX, series="vertical_deviation_m", series_sign=1.0,
        limit="max_vertical_deviation_m", tolerant=False, colour="tab:olive", marker="P",
        heading="did not follow the plan", words=_vertical_words, asked="", sources=("flown",)),
)
KIND_NAMES: tuple[str, ...] = tuple(k.name for k in KINDS)
BY_NAME: dict[str, ViolationKind] = {k.name: k for k in KINDS}
# batch summary columns: sustained violations per source and kind ("planned_curvature", ...,
# "flown_lateral_deviation"), only where the kind applies to the source
VIOLATION_COLUMNS: tuple[str, ...] = tuple(
    f"{source}_{k.name}" for source in SOURCES for k in KINDS if k.applies_to(source)
)


def kind(name: str) -> ViolationKind:
    """The kind called ``name``; raises KeyError for an unknown one."""
    return BY_NAME[name]
