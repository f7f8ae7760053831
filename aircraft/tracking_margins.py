"""An airframe's tracking margins: how far its flights stray from a plan at the planned limits, by turbulence level.

The airframe file's ``[tracking]`` table (read by :mod:`aircraft.airframe`) holds, for every
turbulence level of the plants (:data:`aircraft.types.TURBULENCE_LEVELS`), the largest absolute
vertical and lateral tracking error of the default controller measured by
``bench/bench_tracking_margins.py``, rounded up (docs/flight.md, "Tracking error and planning
margins"). The planner keeps these margins for the flight that will follow.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

from aircraft.types import TURBULENCE_LEVELS


@dataclass(frozen=True)
class TrackingMargins:
    """Vertical and lateral tracking margins (m), one of each per turbulence level of :attr:`levels`."""

    vertical_m: tuple[float, ...]
    lateral_m: tuple[float, ...]
    levels: ClassVar[tuple[str, ...]] = TURBULENCE_LEVELS

    def __post_init__(self) -> None:
        for name in ("vertical_m", "lateral_m"):
            values = tuple(float(v) for v in getattr(self, name))
            if len(values) != len(self.levels) or not all(v >= 0.0 for v in values):  # NaN fails v >= 0 too
                raise ValueError(f"TrackingMargins.{name}: expected {len(self.levels)} values >= 0 "
                                 f"(one per level: {', '.join(self.levels)}), got {getattr(self, name)!r}")
            object.__setattr__(self, name, values)

    @classmethod
    def from_tables(cls, vertical: Mapping[str, float], lateral: Mapping[str, float]) -> TrackingMargins:
        """From the file's ``vertical_error_m`` and ``lateral_error_m`` tables (level -> metres)."""
        return cls(vertical_m=tuple(vertical[level] for level in cls.levels),
                   lateral_m=tuple(lateral[level] for level in cls.levels))

    def _index(self, turbulence: str) -> int:
        if turbulence not in self.levels:
            raise ValueError(f"unknown turbulence level {turbulence!r}; known: {', '.join(self.levels)}")
        return self.levels.index(turbulence)

    def vertical_error_m(self, turbulence: str) -> float:
        """The vertical margin (m) for flights in ``turbulence`` (one of :attr:`levels`)."""
        return self.vertical_m[self._index(turbulence)]

    def lateral_error_m(self, turbulence: str) -> float:
        """The lateral margin (m) for flights in ``turbulence`` (one of :attr:`levels`)."""
        return self.lateral_m[self._index(turbulence)]
