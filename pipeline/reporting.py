"""Check, decide, draw and write a flyability report: the one-call entry points of the commands.

* :func:`make_check_report` checks the planned and/or flown trajectory of a :class:`CheckRequest`,
  decides the verdict and draws the figures (returns the typed report, its dict, HTML and figures, not yet written);
* :func:`check_plan` and :func:`check_flight` make the report of a plan, or of a plan and its
  flight; the ``plan`` and ``fly`` commands' ``--report`` call :func:`write_plan_report` and
  :func:`write_flight_report`, which also write it;
* :func:`write_report` writes ``report.json`` and ``report.html`` atomically.

It sits above :mod:`pipeline.flyability` (the report's content) and :mod:`pipeline.plots` (its
figures, imported only when figures are drawn).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from aircraft.plant import Wind
from flightworthy.protocols import Terrain
from pipeline.config.air import grid_wind_mps
from pipeline.config.scenario import Scenario, with_aircraft
from pipeline.flyability.checker import DEFAULT_MIN_DURATION_S, FLOWN_TOLERANCE, CheckResult, check
from pipeline.flyability.html import render_html
from pipeline.flyability.limits import Limits, aircraft_limits, energy_window_s, judging_limits
from pipeline.flyability.report import (
    Report,
    cruise_speed_mps,
    map_warnings,
    outside_map_record,
    planned_from,
    planner_summary,
    planning_limits_record,
    tracking_from_trajectory,
    wind_of,
)
from pipeline.flyability.trajectory import Trajectory, trajectory_from_flight_log
from pipeline.flyability.verdict import Verdict, decide
from pipeline.io import write_report_files

logger = logging.getLogger(__name__)


def write_report(out_dir: str | Path, report: dict, figures: Mapping[str, bytes] | None = None) -> dict[str, Path]:
    """Write ``report.html`` and ``report.json`` into ``out_dir``; returns their paths."""
    return write_report_files(out_dir, report, render_html(report, figures))


def verdict_lines(report: Mapping, heading: str = "verdict") -> list[str]:
    """The verdict for the terminal: ``"<heading> NOT_FLYABLE"``, then one indented line per grouped
    reason, the diagnosis and the map warnings (a 600-character line helps nobody)."""
    lines = [f"{heading} {report['verdict']}"]
    lines += [f"  - {reason}" for reason in report.get("reasons", [])]
    if report.get("diagnosis") and report.get("verdict") != "ERROR":
        lines.append(f"  diagnosis: {report['diagnosis']}")
    lines += [f"  warning: {text}" for text in map_warnings(report)]
    return lines


# ----------------------------------------------------------------------------------------------
# one-call entry points


@dataclass(frozen=True)
class CheckRequest:
    """What a flyability report is made from: the trajectories to check, what they are judged by and
    what the job knows.

    ``termination`` is the flight's termination value (``"goal_reached"``, ...); without a flown
    trajectory the verdict is judged on the plan (see :mod:`pipeline.flyability.verdict`). The
    flight is held to the corridor around ``planned`` (the log's cross-track columns when it has
    them, else measured against the planned path; neither: the corridor is skipped). ``tracking``
    is the flight's tracking summary (None: from the flown trajectory's cross-track column);
    ``planner`` what ``path.json`` says of the plan; ``extra`` adds top-level entries to the report
    (a batch job's ``refinement`` record, docs/report-schema.md); ``links`` are ``(text, relative
    href)`` pairs shown at the top of the page (a batch job's scenario and index pages).
    """

    terrain: Terrain
    limits: Limits
    planned: Trajectory | None = None
    flown: Trajectory | None = None
    scenario: Scenario | None = None
    termination: str | None = None
    tracking: Mapping | None = None
    seed: int | None = None
    planner: Mapping | None = None
    speed_mps: float | None = None
    min_duration_s: float = DEFAULT_MIN_DURATION_S
    flown_tolerance: float = FLOWN_TOLERANCE
    figures: bool = True
    extra: Mapping | None = None
    links: Sequence[tuple[str, str]] = ()
    # the air mass (docs/flyability.md, "The flight in the air mass"): the steady wind both checks read the
    # air-relative kinds in (``planned`` is then timed through it: planned_from's wind_mps), the planned
    # path in calm air for the side-by-side record, what the flight is judged by (None: the airframe's own,
    # aircraft_limits) and the energy window of its climb (None: the airframe's)
    wind_mps: tuple[float, float, float] | None = None
    planned_calm: Trajectory | None = None
    flown_limits: Limits | None = None
    energy_window_s: float | None = None


def mean_wind_mps(scenario: Scenario, tracking: Mapping | None = None) -> tuple[float, float, float] | None:
    """The steady wind of a flight (its tracking summary's, else the scenario's) in the map's axes; None in calm air."""
    wind = wind_of(tracking, scenario) if scenario is not None else None
    if wind is None or wind[0] == 0.0:
        return None
    return grid_wind_mps(scenario.terrain, Wind(wind[0], wind[1]), source=scenario.source)


@dataclass(frozen=True)
class CheckedReport:
    """A report made but not written: the typed report, its ``report.json`` dict and HTML page, the checks and
    the verdict, and the page's figures (PNG bytes by caption; None when drawn without)."""

    content: Report
    report: dict
    html: str
    figures: Mapping[str, bytes] | None = None

    @property
    def planned(self) -> CheckResult | None:
        return self.content.planned

    @property
    def flown(self) -> CheckResult | None:
        return self.content.flown

    @property
    def verdict(self) -> Verdict:
        return self.content.verdict

    def write(self, out_dir: str | Path) -> dict[str, Path]:
        """Write ``report.html`` and ``report.json`` into ``out_dir``."""
        return write_report_files(out_dir, self.report, self.html)


def make_check_report(request: CheckRequest) -> CheckedReport:
    """Check the planned and/or flown trajectory, decide and draw: the whole report, not yet written."""
    r = request
    start_cpu_s = time.process_time()
    flown_limits = r.flown_limits or (aircraft_limits(r.scenario, r.limits) if r.scenario is not None else r.limits)
    energy_s = r.energy_window_s if r.energy_window_s is not None else (
        energy_window_s(r.scenario) if r.scenario is not None else None)
    planned_check = (check(r.planned, r.limits, r.terrain, source="planned", min_duration_s=r.min_duration_s, wind_mps=r.wind_mps)
                     if r.planned else None)
    flown_check = (check(r.flown, flown_limits, r.terrain, source="flown", min_duration_s=r.min_duration_s, tolerance=r.flown_tolerance,
                         plan_m=r.planned.position_m if r.planned else None, wind_mps=r.wind_mps, energy_window_s=energy_s)
                   if r.flown else None)
    air = {"aircraft_limits": flown_limits.to_dict(), "energy_window_s": energy_s,
           "wind_mps": list(r.wind_mps) if r.wind_mps is not None else [0.0, 0.0, 0.0]}
    if r.planned_calm is not None and r.wind_mps is not None:
        calm = check(r.planned_calm, r.limits, r.terrain, source="planned", min_duration_s=r.min_duration_s)
        air["planned_in_calm_air"] = {"flyable": decide(planned=calm).verdict == "FLYABLE",
                                      "reasons": list(decide(planned=calm).reasons), "summary": calm.summary()}
    verdict = decide(planned=planned_check, flown=flown_check, termination=r.termination)
    tracking = tracking_from_trajectory(r.flown) if r.tracking is None else r.tracking
    content = Report(
        verdict=verdict, limits=r.limits, planned=planned_check, flown=flown_check, scenario=r.scenario,
        tracking=tracking, termination=r.termination, seed=r.seed, planner=r.planner or {}, speed_mps=r.speed_mps,
        extra={"flown_tolerance": r.flown_tolerance, "planning_limits": planning_limits_record(r.scenario),
               "outside_map": outside_map_record(r.terrain, planned=planned_check, flown=flown_check), "air": air,
               **(r.extra or {})},
    )
    report = content.to_dict()
    checked_cpu_s = time.process_time()
    images = None
    if r.figures:
        from pipeline.plots.report import report_figures  # noqa: PLC0415 (matplotlib only when drawing)

        cross = None
        if r.flown is not None:
            series = {k: getattr(r.flown, k) for k in ("cross_track_m", "lateral_cross_track_m", "vertical_cross_track_m")
                      if getattr(r.flown, k) is not None}
            cross = (r.flown.t_s, series) if series else None
        images = report_figures(
            r.terrain, planned=planned_check, flown=flown_check, cross_track=cross,
            start_m=getattr(r.scenario, "start_m", None), goal_m=getattr(r.scenario, "goal_m", None),
            ceiling_m=getattr(r.scenario, "ceiling_m", None), wind=wind_of(tracking, r.scenario),
        )
    page = render_html(report, images, links=r.links)
    end_cpu_s = time.process_time()
    logger.info("  checks took %.3f s CPU, figures and page %.3f s CPU (%d figures, page %d kB)",
                checked_cpu_s - start_cpu_s, end_cpu_s - checked_cpu_s, len(images or ()), len(page) // 1000)
    return CheckedReport(content, report, page, images)


def check_plan(scenario: Scenario, plan, *, limits: Limits | None = None, speed_mps: float | None = None,
               figures: bool = True) -> CheckedReport:
    """Check the planned path (at cruise speed): the report, not yet written.

    ``plan`` as in :func:`planned_from`. Without a flight, the verdict is judged on the plan,
    against :func:`judging_limits` (the airframe's).
    """
    limits = limits or judging_limits(scenario)
    speed_mps = speed_mps or cruise_speed_mps(scenario)
    info = planner_summary(plan)
    wind = mean_wind_mps(scenario)
    return make_check_report(CheckRequest(
        terrain=scenario.terrain, limits=limits, planned=planned_from(plan, speed_mps, wind), scenario=scenario,
        seed=info.get("seed"), planner=info, speed_mps=speed_mps, figures=figures, wind_mps=wind,
        planned_calm=planned_from(plan, speed_mps) if wind is not None else None,
    ))


def check_flight(scenario: Scenario, plan, flight, *, limits: Limits | None = None, speed_mps: float | None = None,
                 seed: int | None = None, figures: bool = True) -> CheckedReport:
    """Check the plan and the flight: the report, not yet written.

    ``flight`` is a :class:`pipeline.flying.FlightResult` (its log, tracking summary, seed and
    aircraft: when the flight used another airframe than the scenario's, the limits and the
    cruise speed are that airframe's) or a bare :class:`flight.log.FlightLog`. ``plan`` as in
    :func:`planned_from`, or None to check the flight alone.
    """
    return make_check_report(flight_request(scenario, plan, flight, limits=limits, speed_mps=speed_mps, seed=seed,
                                            figures=figures))


def flight_request(scenario: Scenario, plan, flight, *, limits: Limits | None = None, speed_mps: float | None = None,
                   seed: int | None = None, figures: bool = True) -> CheckRequest:
    """What :func:`check_flight` checks: the :class:`CheckRequest` of a plan and its flight (same arguments)."""
    from flight.log import tracking_summary  # noqa: PLC0415 (keeps plan-only reports light)
    log = getattr(flight, "log", flight)
    aircraft = getattr(flight, "aircraft", None)
    if aircraft:
        scenario = with_aircraft(scenario, aircraft)
    limits = limits or judging_limits(scenario)  # the flown airframe's limits
    speed_mps = speed_mps or cruise_speed_mps(scenario)
    info = planner_summary(plan) if plan is not None else {}
    if seed is None:
        seed = getattr(flight, "seed", None)
    tracking = dict(getattr(flight, "tracking", None) or tracking_summary(log))
    termination = getattr(log.termination, "value", log.termination)
    wind = mean_wind_mps(scenario, tracking)
    return CheckRequest(
        terrain=scenario.terrain, limits=limits, wind_mps=wind,
        planned=planned_from(plan, speed_mps, wind) if plan is not None else None,
        planned_calm=planned_from(plan, speed_mps) if plan is not None and wind is not None else None,
        flown=trajectory_from_flight_log(log) if len(log.columns["t_s"]) else None,
        scenario=scenario, termination=termination,
        tracking=tracking, seed=seed if seed is not None else info.get("seed"),
        planner=info, speed_mps=speed_mps, figures=figures,
    )


def write_plan_report(out_dir: str | Path, scenario: Scenario, plan, **kwargs) -> dict:
    """``flightworthy plan --report``: :func:`check_plan` (same keyword arguments), written into ``out_dir``; returns the report."""
    made = check_plan(scenario, plan, **kwargs)
    made.write(out_dir)
    return made.report


def write_flight_report(out_dir: str | Path, scenario: Scenario, plan, flight, **kwargs) -> dict:
    """``flightworthy fly --report``: :func:`check_flight` (same keyword arguments), written into ``out_dir``; returns the report."""
    made = check_flight(scenario, plan, flight, **kwargs)
    made.write(out_dir)
    return made.report
