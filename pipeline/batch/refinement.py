"""Raw plans against refined flights, per planner: the table of the scenario pages and of ``index.html``.

For each planner: how many of its raw plans the planned check alone judges FLYABLE (the planner's
own path, before refinement), how many jobs were FLYABLE as flown (the path flown: refined when the
refinement converged, docs/algorithms.md "Refinement"), how many refinements converged or kept the
raw path (already flyable and no longer: ``kept_raw``), and the
median length of the raw and of the flown path over the straight start-goal distance; when the
batch holds jobs of the reference planner :data:`REFERENCE_PLANNER` (OMPL's Dubins-airplane RRT*,
feasible by construction, docs/reference-planners.md), also the median of each job's flown length
over the median length of the reference's own paths (as OMPL planned them, before refinement) in
the same scenario.

The columns are one list, :data:`COLUMNS` (header, cell).
"""

from __future__ import annotations

import html
import statistics
from collections import defaultdict
from collections.abc import Callable, Sequence

from pipeline.batch.job import JobSummary
from pipeline.flyability.verdict import FLYABLE


def _ratio(length_m: float | None, straight_m: float | None) -> float | None:
    if length_m is None or not straight_m:
        return None
    return length_m / straight_m


def _median(values) -> float | None:
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


REFERENCE_PLANNER = "ompl"


def _reference_lengths_m(summaries: Sequence[JobSummary]) -> dict[str, float]:
    """Scenario -> the median length of its reference-planner jobs' own paths (before any refinement;
    scenarios without one: absent)."""
    lengths: dict[str, list[float]] = defaultdict(list)
    for s in summaries:
        own_m = s.metrics.raw_length_m or s.metrics.path_length_m  # raw: OMPL's path, not its refinement
        if s.planner == REFERENCE_PLANNER and own_m:
            lengths[s.scenario].append(own_m)
    return {scenario: statistics.median(values) for scenario, values in lengths.items()}


def refinement_rates(summaries: Sequence[JobSummary]) -> list[dict]:
    """One row per planner (first-seen order); jobs from before refinement was recorded count as not refined.

    ``reference_length_ratio`` is None when no job of the planner shares a scenario with a reference job.
    """
    groups: dict[str, list[JobSummary]] = defaultdict(list)
    for summary in summaries:
        groups[summary.planner].append(summary)
    reference_m = _reference_lengths_m(summaries)
    rows = []
    for planner, members in groups.items():
        metrics = [s.metrics for s in members]
        rows.append({
            "planner": planner, "jobs": len(members),
            "raw_plan_flyable": sum(m.raw_plan_flyable is True for m in metrics),
            "flown_flyable": sum(s.verdict == FLYABLE for s in members),
            "refined": sum(m.refinement == "converged" for m in metrics),
            "raw_kept": sum(m.refinement == "kept_raw" for m in metrics),  # the raw path already flyable and shorter
            "raw_length_ratio": _median(_ratio(m.raw_length_m, m.straight_m) for m in metrics),
            "flown_length_ratio": _median(_ratio(m.path_length_m, m.straight_m) for m in metrics),
            "reference_length_ratio": _median(_ratio(s.metrics.path_length_m, reference_m.get(s.scenario))
                                              for s in members),
        })
    return rows


def _rate(count: int, jobs: int) -> str:
    return f"{count} of {jobs} ({100 * count / jobs:.0f} %)" if jobs else "–"


def _number(value: float | None) -> str:
    return "–" if value is None else f"{value:.3f}"


# (header, cell of a row): the table's columns, in order
COLUMNS: list[tuple[str, Callable[[dict], str]]] = [
    ("planner", lambda r: html.escape(r["planner"])),
    ("jobs", lambda r: str(r["jobs"])),
    ("raw plans FLYABLE (planned check)", lambda r: _rate(r["raw_plan_flyable"], r["jobs"])),
    ("refined plans FLYABLE (flown)", lambda r: _rate(r["flown_flyable"], r["jobs"])),
    ("refinements converged (or raw path kept)", lambda r: _rate(r["refined"] + r["raw_kept"], r["jobs"])
     + (f", {r['raw_kept']} kept" if r["raw_kept"] else "")),
    ("raw length / straight (median)", lambda r: _number(r["raw_length_ratio"])),
    ("flown length / straight (median)", lambda r: _number(r["flown_length_ratio"])),
]
REFERENCE_COLUMN = (f"flown length / {REFERENCE_PLANNER}'s own path (median)", lambda r: _number(r["reference_length_ratio"]))


def refinement_table(rows: list[dict]) -> str:
    """The HTML table of :func:`refinement_rates` rows (the reference column only when a reference ran)."""
    columns = COLUMNS + ([REFERENCE_COLUMN] if any(r["reference_length_ratio"] is not None for r in rows) else [])
    head = "<tr>" + "".join(f"<th>{html.escape(name)}</th>" for name, _ in columns) + "</tr>"
    body = "".join("<tr>" + "".join(f"<td>{cell(r)}</td>" for _, cell in columns) + "</tr>" for r in rows)
    return f"<table>{head}{body}</table>"


def refinement_section(summaries: Sequence[JobSummary]) -> str:
    """The ``<h2>`` section of a batch page: raw plans vs refined flights per planner."""
    return ("<h2>Raw plans and refined flights per planner</h2>"
            "<p>Raw: the planner's own path, judged by the planned check alone. Refined: the path flown (refined where "
            "the refinement converged), judged by the flight.</p>" + refinement_table(refinement_rates(summaries)))
