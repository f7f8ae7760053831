"""Flyability as a probability: N flights of one plan in independent turbulence, P(FLYABLE) and its interval.

Turbulence is random, so one flight's verdict is one draw. A plan flown with N turbulence seeds
gives k FLYABLE flights; the estimate is k / N with the 95 % Wilson score interval (Wilson 1927,
doi:10.1080/01621459.1927.10502953), which, unlike the normal approximation, stays inside [0, 1]
and keeps its coverage for small N and for k at 0 or N (Newcombe 1998,
doi:10.1002/(SICI)1097-0258(19980430)17:8<857::AID-SIM777>3.0.CO;2-E).

The verdict of the plan (docs/batch.md, "Flyability as a probability"): FLYABLE when k / N is at
least ``min_p_flyable`` (default 1: every flight FLYABLE, so that one flight is judged as it
always was), else NOT_FLYABLE. The worst flight (:func:`worst_key`) is the one the report shows.
Pure arithmetic: no file, no figure.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import NormalDist

from pipeline.flyability.verdict import FLYABLE, GOAL_REACHED, NOT_FLYABLE

CONFIDENCE = 0.95
Z_95 = NormalDist().inv_cdf(0.5 + CONFIDENCE / 2.0)  # 1.959964...: the two-sided 95 % normal quantile
EVERY_FLIGHT = 1.0  # the default min_p_flyable: FLYABLE only if every flight is


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion: the p for which |k - n p| <= z sqrt(n p (1 - p)).

    ``(centre -+ half) / (1 + z^2 / n)`` with centre ``p^ + z^2 / 2n`` and half
    ``z sqrt(p^ (1 - p^) / n + z^2 / 4n^2)``; the ends are clipped to [0, 1] against rounding (at
    k = 0 the lower end is exactly 0, at k = n the upper exactly 1).
    """
    if trials < 1 or not 0 <= successes <= trials:
        raise ValueError(f"expected 0 <= successes <= trials and trials >= 1, got {successes} of {trials}")
    n, p = float(trials), successes / trials
    z2 = z * z
    scale = 1.0 + z2 / n
    centre = p + z2 / (2.0 * n)
    half = z * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n))
    low = 0.0 if successes == 0 else max(0.0, (centre - half) / scale)
    high = 1.0 if successes == trials else min(1.0, (centre + half) / scale)
    return low, high


@dataclass(frozen=True)
class FlightOutcome:
    """One flight of the plan: its index (``flights/seed-<index>``), turbulence seed and check in brief.

    ``sustained_violation_s`` is the summed duration of the flight's sustained violations and
    terrain strikes (the planned path's are the same for every flight and not counted).
    """

    index: int
    seed: int
    verdict: str
    termination: str | None
    sustained_violation_s: float
    cross_track_max_m: float | None
    reasons: tuple[str, ...] = ()

    @property
    def reached_goal(self) -> bool:
        return self.termination == GOAL_REACHED

    def to_dict(self) -> dict:
        return {"index": self.index, "seed": self.seed, "verdict": self.verdict, "termination": self.termination,
                "sustained_violation_s": self.sustained_violation_s, "cross_track_max_m": self.cross_track_max_m,
                "folder": flight_folder(self.index)}


def flight_folder(index: int) -> str:
    """Where flight ``index`` of a plan is written, relative to the plan's folder."""
    return f"flights/seed-{index}"


def worst_key(flight: FlightOutcome) -> tuple:
    """Sort key, smallest = worst: NOT_FLYABLE before FLYABLE; among them a flight that did not reach the
    goal (a strike, a stall, a time-out: it ended the flight) first, then the most sustained violation
    time, then the largest cross-track error (the FLYABLE flight nearest to failing), then the lowest index."""
    cross = flight.cross_track_max_m if flight.cross_track_max_m is not None else -math.inf
    return (flight.verdict == FLYABLE, flight.reached_goal, -flight.sustained_violation_s, -cross, flight.index)


def verdict_of(flyable: int, flights: int, min_p_flyable: float = EVERY_FLIGHT) -> str:
    """The plan's verdict: FLYABLE when ``flyable / flights >= min_p_flyable`` (the rule in the module docstring)."""
    if not 0.0 < min_p_flyable <= 1.0:
        raise ValueError(f"min_p_flyable must be in (0, 1], got {min_p_flyable}")
    return FLYABLE if flyable / flights >= min_p_flyable else NOT_FLYABLE


@dataclass(frozen=True)
class FlyabilityEstimate:
    """P(FLYABLE) of one plan from its flights, the plan's verdict and its worst flight."""

    flights: tuple[FlightOutcome, ...]
    min_p_flyable: float = EVERY_FLIGHT

    def __post_init__(self) -> None:
        if not self.flights:
            raise ValueError("an estimate needs at least one flight")
        object.__setattr__(self, "flights", tuple(sorted(self.flights, key=lambda f: f.index)))

    @property
    def count(self) -> int:
        return len(self.flights)

    @property
    def flyable(self) -> int:
        return sum(f.verdict == FLYABLE for f in self.flights)

    @property
    def p_flyable(self) -> float:
        return self.flyable / self.count

    @property
    def interval(self) -> tuple[float, float]:
        return wilson_interval(self.flyable, self.count)

    @property
    def verdict(self) -> str:
        return verdict_of(self.flyable, self.count, self.min_p_flyable)

    @property
    def worst(self) -> FlightOutcome:
        return min(self.flights, key=worst_key)

    def rule_text(self) -> str:
        if self.min_p_flyable >= EVERY_FLIGHT:
            return "FLYABLE only if every flight is"
        return f"FLYABLE when P(FLYABLE) >= {self.min_p_flyable:g}"

    def text(self) -> str:
        """"P(FLYABLE) = 0.80 (4 of 5 flights), 95 % Wilson interval 0.38–0.96"."""
        return f"P(FLYABLE) = {self.p_flyable:.2f} ({self.flyable} of {self.count} flights), {interval_text(*self.interval)}"

    def reasons(self) -> tuple[str, ...]:
        """The plan's reasons: the estimate and the rule, then the worst flight's reasons, each naming it."""
        worst = self.worst
        lead = f"{self.text()}; {self.rule_text()}"
        return (lead,) + tuple(f"worst flight (seed-{worst.index}, seed {worst.seed}): {r}" for r in worst.reasons)

    def to_dict(self) -> dict:
        """``report.json``'s ``monte_carlo`` (docs/report-schema.md)."""
        low, high = self.interval
        worst = self.worst
        return {
            "flights": self.count, "flyable": self.flyable, "p_flyable": self.p_flyable,
            "interval": {"low": low, "high": high, "confidence": CONFIDENCE, "method": "wilson"},
            "min_p_flyable": self.min_p_flyable, "rule": self.rule_text(), "verdict": self.verdict,
            "worst": {**worst.to_dict(), "reasons": list(worst.reasons),
                      "ranked_by": "NOT_FLYABLE first, then not reaching the goal, then the most sustained violation time, "
                                   "then the largest cross-track error"},
            "seeds": [f.to_dict() for f in self.flights],
        }


def interval_text(low: float, high: float) -> str:
    return f"95 % Wilson interval {low:.2f}–{high:.2f}"


def pooled(counts: Sequence[tuple[int, int]]) -> tuple[int, int] | None:
    """(flyable, flights) summed over plans, or None when there are none."""
    flyable = sum(k for k, _ in counts)
    flights = sum(n for _, n in counts)
    return (flyable, flights) if flights else None
