"""A plan flown N times in independent turbulence: each flight's files and check, P(FLYABLE), the plan's report.

Shared by a batch job with ``turbulence_seeds = N`` (:func:`pipeline.batch.job.plan_and_fly`) and
``flightworthy fly --monte-carlo N``. The plan is made once (planning and refinement are
deterministic for a seed); flight k flies it with turbulence seed k of
:func:`pipeline.seeds.turbulence_seeds` and its files go to ``flights/seed-<k>/`` of the plan's
folder: ``flight.csv``, ``tracking.json`` (written by the caller's ``fly_one``), then its own check,
``report.html`` and ``report.json``. The plan's report (returned, written by the caller last) is the
worst flight's report with the plan's verdict, the estimate as ``monte_carlo``
(:class:`pipeline.flyability.probability.FlyabilityEstimate`), the worst flight's figures and the
figure of every flight (:mod:`pipeline.plots.monte_carlo`). docs/batch.md, "Flyability as a probability".
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from pipeline.flyability.html import render_html
from pipeline.flyability.probability import FlightOutcome, FlyabilityEstimate, flight_folder, worst_key
from pipeline.flyability.report import wind_of
from pipeline.reporting import CheckedReport, CheckRequest, make_check_report

PLAN_PAGE_LINK = ("every flight of this plan", "../../report.html")  # from flights/seed-<k>/report.html

# fly_one(index, seed, folder): fly flight ``index`` with turbulence ``seed``, write its flight files into
# ``folder`` and return the request of its check (figures and links are set here)
FlyOne = Callable[[int, int, Path], CheckRequest]


@dataclass(frozen=True)
class PlanReport:
    """The plan's report made from its N flights, not yet written: ``report`` (report.json), ``html``, the
    estimate and the worst flight's own report (its checks and figures)."""

    report: dict
    html: str
    estimate: FlyabilityEstimate
    worst: CheckedReport


def flight_outcome(index: int, seed: int, made: CheckedReport) -> FlightOutcome:
    """One flight's check in brief (:class:`FlightOutcome`): verdict, end, sustained violation time, cross-track."""
    flown = made.flown
    sustained_s = 0.0 if flown is None else float(sum(v.duration_s for v in flown.violations if v.sustained or v.terrain_strike))
    cross = (made.report.get("tracking") or {}).get("cross_track_max_m")
    return FlightOutcome(index=index, seed=int(seed), verdict=made.verdict.verdict, termination=made.report.get("termination"),
                         sustained_violation_s=sustained_s, cross_track_max_m=None if cross is None else float(cross),
                         reasons=tuple(made.verdict.reasons))


def fly_plan(folder: Path, seeds: Sequence[int], fly_one: FlyOne, *, min_p_flyable: float, plan_seed: int,
             links: Sequence[tuple[str, str]] = ()) -> PlanReport:
    """Fly the plan once per seed into ``folder/flights/seed-<k>/`` and make the plan's report (each
    request of ``fly_one`` holds the plan as its ``planned`` trajectory).

    Each flight's report is written as soon as it is checked (without figures: they cost more CPU
    than a flight, docs/performance.md); only the worst flight's request is kept in memory, and its
    report is made again with figures for the plan's page. ``plan_seed`` is the plan's seed (the
    job's): the plan's ``report.json`` says it, each flight's says its turbulence seed. ``links`` lead
    the plan's page (a batch job's scenario page and index).
    """
    from pipeline.plots.monte_carlo import FlownTrack, monte_carlo_figure, thin  # noqa: PLC0415 (matplotlib)

    outcomes: list[FlightOutcome] = []
    tracks: list[FlownTrack] = []
    worst: tuple[FlightOutcome, CheckRequest] | None = None
    for index, seed in enumerate(seeds):
        target = folder / flight_folder(index)
        request = fly_one(index, seed, target)
        made = make_check_report(dataclasses.replace(request, figures=False, links=(PLAN_PAGE_LINK, *request.links)))
        made.write(target)
        outcome = flight_outcome(index, seed, made)
        outcomes.append(outcome)
        tracks.append(FlownTrack(index, outcome.verdict, thin(request.flown.position_m) if request.flown is not None else None))
        if worst is None or worst_key(outcome) < worst_key(worst[0]):
            worst = (outcome, request)
    estimate = FlyabilityEstimate(tuple(outcomes), min_p_flyable)
    worst_outcome, worst_request = worst
    shown = make_check_report(dataclasses.replace(worst_request, figures=True, links=tuple(links)))
    report = plan_report(shown.report, estimate, plan_seed)
    scenario = worst_request.scenario
    figure = monte_carlo_figure(
        worst_request.terrain, worst_request.planned.position_m, tracks, worst_index=worst_outcome.index,
        start_m=getattr(scenario, "start_m", None), goal_m=getattr(scenario, "goal_m", None),
        wind=wind_of(worst_request.tracking, scenario), title=f"{estimate.count} flights of one plan: {estimate.text()}")
    html = render_html(report, shown.figures, links=tuple(links), monte_carlo_figure=figure)
    return PlanReport(report=report, html=html, estimate=estimate, worst=shown)


def plan_report(worst_report: dict, estimate: FlyabilityEstimate, plan_seed: int) -> dict:
    """The plan's ``report.json``: the worst flight's report with the plan's verdict, reasons and seed and
    the estimate as ``monte_carlo`` (docs/report-schema.md)."""
    worst = estimate.worst
    return {**worst_report, "verdict": estimate.verdict, "reasons": list(estimate.reasons()), "seed": plan_seed,
            "diagnosis": f"worst flight (seed-{worst.index}): {worst_report.get('diagnosis') or '–'}",
            "monte_carlo": estimate.to_dict()}
