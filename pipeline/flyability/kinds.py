"""The one table of violation kinds: what the checker measures, and how every output shows it.

Each :class:`ViolationKind` says which per-sample series of a check it judges (an attribute of
:class:`~pipeline.flyability.checker.CheckResult`, with a sign), which field of
:class:`~pipeline.flyability.limits.Limits` bounds it and in which direction, its units in
``report.json`` and for people, and its colour and marker in plots. The checker, the verdict's
reasons, the batch summary's columns, the report tables and the plots all read this table, so a
new kind is one row here plus the series it reads (README, "Where to change things").
Imports nothing from the project.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

MAX = "max"  # a value above the limit violates it
MIN = "min"  # a value below the limit violates it


@dataclass(frozen=True)
class ViolationKind:
    """One kind of violation. ``series_sign`` turns the stored series into the judged one
    (descent magnitude = -climb angle); ``tolerant`` kinds accept the flown tolerance."""

    name: str
    label: str  # for people: "turn (curvature)"
    unit: str  # of ``worst``, ``limit`` and ``margin`` in report.json
    display_unit: str
    display_scale: float  # display value = scale * SI value
    display_format: str  # format spec of a display value
    direction: str  # MAX or MIN
    series: str  # CheckResult attribute holding the per-sample values
    series_sign: float
    limit: str  # Limits attribute holding the limit
    tolerant: bool
    colour: str
    marker: str

    def values(self, result) -> object:
        """The judged per-sample values of ``result`` (anything with the ``series`` attribute)."""
        values = getattr(result, self.series)
        return values if self.series_sign == 1.0 else self.series_sign * values

    def limit_of(self, limits) -> float:
        return float(getattr(limits, self.limit))

    def display(self, value: float | None) -> float | None:
        """``value`` in the display unit (degrees for angles)."""
        return None if value is None else self.display_scale * value

    def text(self, value: float | None) -> str:
        """``value`` as people read it, in the display unit, without the unit."""
        if value is None:
            return "–"
        shown = self.display(value)
        return "inf" if math.isinf(shown) else format(shown, self.display_format)

    @property
    def relation(self) -> str:
        """How the worst value stands to the limit, in words."""
        return "above" if self.direction == MAX else "below"


KINDS: tuple[ViolationKind, ...] = (
    ViolationKind("curvature", "curvature", "1/m", "1/m", 1.0, ".4g", MAX, "curvature_per_m", 1.0,
                  "max_curvature_per_m", True, "tab:red", "X"),
    ViolationKind("climb", "climb angle", "rad", "deg", math.degrees(1.0), ".2f", MAX, "climb_rad", 1.0,
                  "max_climb_rad", True, "tab:orange", "^"),
    ViolationKind("descent", "descent angle", "rad", "deg", math.degrees(1.0), ".2f", MAX, "climb_rad", -1.0,
                  "max_descent_rad", True, "tab:purple", "v"),
    ViolationKind("clearance", "terrain clearance", "m", "m", 1.0, ".1f", MIN, "clearance_m", 1.0,
                  "min_clearance_m", False, "magenta", "s"),
)
KIND_NAMES: tuple[str, ...] = tuple(k.name for k in KINDS)
BY_NAME: dict[str, ViolationKind] = {k.name: k for k in KINDS}
SOURCES: tuple[str, ...] = ("planned", "flown")
# batch summary columns: sustained violations per source and kind ("planned_curvature", ...)
VIOLATION_COLUMNS: tuple[str, ...] = tuple(f"{source}_{kind}" for source in SOURCES for kind in KIND_NAMES)


def kind(name: str) -> ViolationKind:
    """The kind called ``name``; raises KeyError for an unknown one."""
    return BY_NAME[name]
