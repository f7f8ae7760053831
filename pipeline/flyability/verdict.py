"""The verdict of a job: FLYABLE, NOT_FLYABLE or ERROR, with the reasons in words.

Rule (README, "Flyability"):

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
planner asked for something the aircraft cannot do" (sustained planned violations) from "the
plan was feasible but the flight failed to follow it" (docs/flyability.md).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from pipeline.errors import EXIT_JOB_ERROR, EXIT_NOT_FLYABLE, EXIT_OK
from pipeline.flyability.checker import CheckResult, Violation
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
    planned_problems = _problems(planned) if planned is not None else []
    if flown is None:
        reasons = [f"planned: {text}" for text in planned_problems]
        if termination is not None:  # a flight was attempted and ended before its first logged sample
            reasons.append(f"the flight did not start (termination: {termination})")
            diagnosis = _diagnosis(planned_problems, None) if planned_problems else "the aircraft could not start on the planned path"
            return Verdict(NOT_FLYABLE, tuple(reasons), "planned", diagnosis)
        verdict = NOT_FLYABLE if reasons else FLYABLE
        note = "judged on the planned path only (not flown)"
        return Verdict(verdict, tuple(reasons) or (note,), "planned", _diagnosis(planned_problems, None))
    reasons = [f"flown: {text}" for text in _problems(flown)]
    if termination != GOAL_REACHED:
        reasons.append(f"the flight did not reach the goal (termination: {termination or 'unknown'})")
    verdict = NOT_FLYABLE if reasons else FLYABLE
    return Verdict(verdict, tuple(reasons), "flown", _diagnosis(planned_problems, reasons))


def _problems(result: CheckResult) -> list[str]:
    out = [describe(v) for v in result.sustained]
    out += [describe(v) for v in result.transient if v.terrain_strike]
    return out


def _diagnosis(planned_problems: list[str], flown_reasons: list[str] | None) -> str:
    planned_bad = bool(planned_problems)
    if flown_reasons is None:
        return ("the planner asked for something the aircraft cannot do" if planned_bad
                else "the planned path is within the limits")
    if not flown_reasons:
        return ("the aircraft flew within the limits although the plan exceeded them" if planned_bad
                else "plan and flight within the limits")
    if planned_bad:
        return "the planner asked for something the aircraft cannot do"
    return "the plan was feasible but the controller or aircraft failed to follow it"


def describe(violation: Violation) -> str:
    """One line about a violation, in user units (degrees for angles)."""
    kind = kind_of(violation.kind)
    unit = kind.display_unit
    span = f"{violation.t_start_s:.1f}-{violation.t_end_s:.1f} s"
    name = "terrain strike" if violation.terrain_strike else violation.kind
    strength = "sustained" if violation.sustained else "transient"
    text = (f"{strength} {name} violation at {span}: worst {kind.text(violation.worst)} {unit} "
            f"{kind.relation} the limit {kind.text(violation.limit)} {unit}")
    if violation.terrain_strike:
        text += f" (below ground from t = {violation.terrain_strike_t_s:.2f} s)"
    return text
