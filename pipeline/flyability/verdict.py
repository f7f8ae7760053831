"""The verdict of a job: FLYABLE, NOT_FLYABLE or ERROR, with the reasons in words.

Rule (docs/flyability.md, "Verdict"):

* ``ERROR`` -- planning or flying failed (an exception, a trim failure); the error is the reason.
* ``FLYABLE`` -- the flown trajectory has no sustained violation, never went below the terrain and
  the flight ended with ``goal_reached``.
* ``NOT_FLYABLE`` -- otherwise; every sustained flown violation, a terrain strike (even a
  transient one: a strike ends a real flight) and a termination other than ``goal_reached`` is a
  reason.

When nothing was flown (``flightworthy plan --report``) the planned path is judged by the same
rule without the goal condition and ``basis`` says ``"planned"``; a flight that was attempted but
ended before its first sample (a termination but no flown trajectory, e.g. ``trim_failed`` on a
too steep first segment) is ``NOT_FLYABLE``. The ``diagnosis`` separates "the
planner asked for something the aircraft cannot do" (sustained planned violations, named with the
altitudes where the plan asks for them) from "the plan was feasible but the flight failed to
follow it" (docs/flyability.md).

Reasons are grouped so that a person can read them: one line per source and kind (terrain
strikes first, on a line of their own) with the number of intervals, their time span and the
worst value against its limit in the units people use (:class:`ReasonGroup`; the words per kind
are in :mod:`pipeline.flyability.kinds`). Every interval stays in the check's ``violations``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from pipeline.errors import EXIT_JOB_ERROR, EXIT_NOT_FLYABLE, EXIT_OK
from pipeline.flyability.checker import CheckResult, Violation
from pipeline.flyability.kinds import MAX, STRIKE_HEADING, describe_strike, kind_names
from pipeline.flyability.kinds import kind as kind_of

FLYABLE = "FLYABLE"
NOT_FLYABLE = "NOT_FLYABLE"
ERROR = "ERROR"
VERDICTS = (FLYABLE, NOT_FLYABLE, ERROR)
# page colours: a verdict banner (strong) and a table cell (pale); plot markers
VERDICT_COLOURS = {FLYABLE: "#1a7f37", NOT_FLYABLE: "#c62828", ERROR: "#6a1b9a"}
VERDICT_CELL_COLOURS = {FLYABLE: "#c7ecc9", NOT_FLYABLE: "#f7c5c2", ERROR: "#d9d9d9"}
VERDICT_MARKERS = {FLYABLE: ("o", "#1a9641"), NOT_FLYABLE: ("X", "#d7191c"), ERROR: ("s", "#555555")}


def exit_code_for_verdicts(verdicts: Iterable[str]) -> int:
    """The exit code of a set of verdicts (:mod:`pipeline.errors`): 3 if any is ERROR, else 1 if any
    is not FLYABLE, else 0 (also for none)."""
    seen = set(verdicts)
    if ERROR in seen:
        return EXIT_JOB_ERROR
    if seen - {FLYABLE}:
        return EXIT_NOT_FLYABLE
    return EXIT_OK
GOAL_REACHED = "goal_reached"


def termination_exit_code(termination: str | None) -> int:
    """The exit code a flight's end alone decides (``fly`` without ``--report``): 0 for
    ``goal_reached``, else 1, as :func:`decide` makes any other end NOT_FLYABLE."""
    return EXIT_OK if termination == GOAL_REACHED else EXIT_NOT_FLYABLE


@dataclass(frozen=True)
class Verdict:
    """The verdict, the reasons behind it, what it was judged on and the planned-vs-flown diagnosis."""

    verdict: str
    reasons: tuple[str, ...]
    basis: str  # "flown", "planned" or "none" (ERROR before anything could be checked)
    diagnosis: str


def decide(
    *,
    planned: CheckResult | None = None,
    flown: CheckResult | None = None,
    termination: str | None = None,
    error: str | None = None,
) -> Verdict:
    """Apply the verdict rule to the checks of one job (see the module docstring)."""
    if error is not None:
        return Verdict(ERROR, (error,), "none", "the job failed before a verdict could be reached")
    if flown is None and planned is None:
        return Verdict(ERROR, ("nothing to check: neither a planned nor a flown trajectory",), "none", "")
    planned_problems = reason_groups(planned) if planned is not None else []
    if flown is None:
        reasons = [group.text() for group in planned_problems]
        if termination is not None:  # a flight was attempted and ended before its first logged sample
            reasons.append(f"the flight did not start (termination: {termination})")
            diagnosis = _diagnosis(planned_problems, None) if planned_problems else "the aircraft could not start on the planned path"
            return Verdict(NOT_FLYABLE, tuple(reasons), "planned", diagnosis)
        verdict = NOT_FLYABLE if reasons else FLYABLE
        note = "judged on the planned path only (not flown)"
        return Verdict(verdict, tuple(reasons) or (note,), "planned", _diagnosis(planned_problems, None))
    reasons = [group.text() for group in reason_groups(flown)]
    if termination != GOAL_REACHED:
        reasons.append(f"the flight did not reach the goal (termination: {termination or 'unknown'})")
    verdict = NOT_FLYABLE if reasons else FLYABLE
    if planned is None:  # a log judged alone: nothing tells the planner's part from the flight's
        diagnosis = ("no plan was given: the flight broke the limits, whether or not a plan asked for it" if reasons
                     else "the flight within the limits (no plan given)")
        return Verdict(verdict, tuple(reasons), "flown", diagnosis)
    return Verdict(verdict, tuple(reasons), "flown", _diagnosis(planned_problems, reasons, flown, termination))


# ----------------------------------------------------------------------------------------------
# reasons


@dataclass(frozen=True)
class ReasonGroup:
    """The violations of one source and kind that make one reason line.

    ``strike`` groups hold the clearance intervals that went below ground (sustained or not: a
    strike ends a real flight); the other groups hold sustained intervals only.
    """

    source: str
    kind: str
    strike: bool
    violations: tuple[Violation, ...]

    @property
    def worst(self) -> Violation:
        """The interval that exceeds its limit the most, relative to that limit (limits vary with
        altitude, so the largest value is not always the largest excess); for MIN kinds the smallest margin."""
        if kind_of(self.kind).direction == MAX:
            return max(self.violations, key=lambda v: v.worst / v.limit if v.limit > 0 else math.inf)
        return min(self.violations, key=lambda v: v.margin)

    @property
    def t_start_s(self) -> float:
        return min(v.t_start_s for v in self.violations)

    @property
    def t_end_s(self) -> float:
        return max(v.t_end_s for v in self.violations)

    def text(self) -> str:
        """"flown: turns too tight: tightest turn radius 62 m, ...; 3 sustained intervals at t = 12.0–95.5 s"."""
        worst = self.worst
        if self.strike:
            first = min(v.terrain_strike_t_s for v in self.violations)
            heading, words = STRIKE_HEADING, describe_strike(first, worst.worst, worst.limit)
        else:
            kind = kind_of(self.kind)
            heading, words = kind.heading, kind.describe_worst(worst.worst, worst.limit)
        return f"{self.source}: {heading}: {words}; {self._count_text()} at t = {_span(self.t_start_s, self.t_end_s)} s"

    def _count_text(self) -> str:
        n = len(self.violations)
        noun = "interval" if n == 1 else "intervals"
        if not self.strike:
            return f"{n} sustained {noun}"
        # a strike's interval is the clearance interval it lies in: below ground only from the strike on (the
        # strike's own words say when), the rest of it below the floor only (the ground itself when none is required)
        where = "below ground" if all(v.limit <= 0.0 for v in self.violations) else "below the clearance floor"
        return f"{n} {noun} {where}"


def reason_groups(result: CheckResult) -> list[ReasonGroup]:
    """The problems of a check, grouped: terrain strikes first, then one group per kind in table order."""
    strikes = tuple(v for v in result.violations if v.terrain_strike)
    groups = [ReasonGroup(result.source, strikes[0].kind, True, strikes)] if strikes else []
    for name in kind_names():
        members = tuple(v for v in result.sustained if v.kind == name and not v.terrain_strike)
        if members:
            groups.append(ReasonGroup(result.source, name, False, members))
    return groups


def describe(violation: Violation) -> str:
    """One line about one violation, worded like a reason (sustained or not)."""
    group = ReasonGroup(violation.source, violation.kind, violation.terrain_strike, (violation,))
    if violation.sustained or violation.terrain_strike:
        return group.text()
    kind = kind_of(violation.kind)
    return (f"{violation.source}: transient {kind.label} exceedance: "
            f"{kind.describe_worst(violation.worst, violation.limit)} at t = "
            f"{_span(violation.t_start_s, violation.t_end_s)} s")


def _span(t_start_s: float, t_end_s: float) -> str:
    # Rounded to the microsecond first: a log's clock sums its steps (1.8499999999999983 for 1.85),
    # its CSV holds 9 digits, and both must read the same.
    return f"{round(t_start_s, 6):.1f}–{round(t_end_s, 6):.1f}"


# ----------------------------------------------------------------------------------------------
# diagnosis


def _diagnosis(planned_problems: Sequence[ReasonGroup], flown_reasons: list[str] | None, flown: CheckResult | None = None,
               termination: str | None = None) -> str:
    asked = planner_asked(planned_problems)
    if flown_reasons is None:
        return asked or "the planned path is within the limits"
    if not flown_reasons:
        return (f"the aircraft flew within the limits although {asked}" if asked
                else "plan and flight within the limits")
    if asked:
        return asked
    followed = _followed_within_corridor(flown, termination)
    if followed:
        return (f"the plan keeps every limit and the flight kept to its corridor around it ({followed}), yet it broke "
                f"them: the plan left too little margin for the flight's own error")
    return "the plan was feasible but the controller or aircraft failed to follow it"


def _followed_within_corridor(flown: CheckResult | None, termination: str | None) -> str:
    """'up to 3.1 m off laterally, 0.8 m vertically' when the flight reached the goal without leaving its
    corridor (the corridor measured and no sustained deviation), else ''."""
    if flown is None or termination != GOAL_REACHED:
        return ""
    lateral, vertical = flown.lateral_deviation_m, flown.vertical_deviation_m
    if lateral is None or vertical is None:
        return ""
    if any(v.kind in ("lateral_deviation", "vertical_deviation") for v in flown.sustained):
        return ""
    return f"up to {float(lateral.max()):.1f} m off laterally, {float(vertical.max()):.1f} m vertically"


def planner_asked(planned_problems: Sequence[ReasonGroup]) -> str:
    """"the planner asked for climbs the aircraft cannot sustain at 2.2–2.9 km and ..."; '' if nothing.

    One phrase per kind (a terrain strike is a clearance problem), with the altitude range of the
    planned samples inside its intervals.
    """
    by_kind: dict[str, list[Violation]] = {}
    for group in planned_problems:
        by_kind.setdefault(group.kind, []).extend(group.violations)
    phrases = [f"{kind_of(name).asked} at {_altitude_range(by_kind[name])}" for name in kind_names() if name in by_kind]
    if not phrases:
        return ""
    listed = phrases[0] if len(phrases) == 1 else ", ".join(phrases[:-1]) + " and " + phrases[-1]
    return f"the planner asked for {listed}"


def _altitude_range(violations: Sequence[Violation]) -> str:
    """Altitudes of the violating samples: "2.2–2.9 km" from 1 km up, "310–480 m" below."""
    low = min(v.altitude_range_m[0] for v in violations)
    high = max(v.altitude_range_m[1] for v in violations)
    if max(abs(low), abs(high)) >= 1000.0:
        texts, unit = (f"{low / 1000:.1f}", f"{high / 1000:.1f}"), "km"
    else:
        texts, unit = (f"{low:.0f}", f"{high:.0f}"), "m"
    return f"{texts[0]} {unit}" if texts[0] == texts[1] else f"{texts[0]}–{texts[1]} {unit}"
