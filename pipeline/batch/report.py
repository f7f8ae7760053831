"""The batch's HTML and JSON: ``OUT/index.html`` and ``OUT/<scenario>/report.{html,json}``.

A scenario report gathers every job of the scenario: the overlay figure of
:mod:`pipeline.plots.batch`, a job table linking each job's own report, and the flyable rate per
planner and per controller with the dominant problem (the column of summary.csv that the most
not-FLYABLE jobs of the group have, or the termination reason of flights that did not reach the
goal). When the batch flies each plan N > 1 times (``turbulence_seeds``), the rates add P(FLYABLE)
over the group's flights with its 95 % Wilson interval and the job table each plan's; the figure
shows each job's worst flight.
Pages are self-contained: the figure is embedded as base64.
"""

from __future__ import annotations

import base64
import html
import logging
import math
from collections import Counter, defaultdict
from collections.abc import Sequence
from pathlib import Path

from pipeline.batch.job import JobSummary
from pipeline.batch.jobs import JobSpec
from pipeline.batch.refinement import refinement_rates, refinement_section
from pipeline.flyability.kinds import violation_columns
from pipeline.flyability.probability import interval_text, pooled, wilson_interval
from pipeline.flyability.verdict import ERROR, FLYABLE, NOT_FLYABLE, VERDICT_CELL_COLOURS
from pipeline.io import write_json_atomic, write_text_atomic

logger = logging.getLogger(__name__)

STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: left; }
th { background: #eee; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
""" + " ".join(f".{verdict} {{ background: {colour}; }}" for verdict, colour in VERDICT_CELL_COLOURS.items()) + """
img { max-width: 100%; border: 1px solid #ccc; }
.note { color: #a40; font-weight: bold; }
"""


def dominant_problem(summaries: Sequence[JobSummary]) -> str:
    """The violation column (or ``termination:<reason>``, ``error``) found in the most jobs that are
    not FLYABLE, as "flown_curvature (3 of 10 jobs)"; '' if every job is FLYABLE.

    FLYABLE jobs are left out: their transient exceedances and a plan the flight coped with are no
    problem, and counting them would name "curvature" the dominant problem of a flyable batch.
    """
    counts: Counter = Counter()
    for summary in summaries:
        if summary.verdict == FLYABLE:
            continue
        for column in violation_columns():
            if summary.violation_count(column):
                counts[column] += 1
        termination = summary.metrics.termination
        if summary.verdict == NOT_FLYABLE and termination and termination != "goal_reached":
            counts[f"termination:{termination}"] += 1
        if summary.verdict == ERROR:
            counts["error"] += 1
    if not counts:
        return ""
    order = list(violation_columns())
    kind, count = min(counts.items(), key=lambda kv: (-kv[1], order.index(kv[0]) if kv[0] in order else len(order), kv[0]))
    return f"{kind} ({count} of {len(summaries)} jobs)"


def has_monte_carlo(summaries: Sequence[JobSummary]) -> bool:
    """Whether any job flew its plan N > 1 times (the pages then show P(FLYABLE))."""
    return any(s.metrics.monte_carlo is not None for s in summaries)


def flight_counts(summaries: Sequence[JobSummary]) -> dict:
    """P(FLYABLE) over the flights of the jobs' plans pooled (ERROR jobs flew none): ``flights``,
    ``flyable_flights``, ``p_flyable``, ``p_flyable_low``, ``p_flyable_high`` (None without flights).

    The interval treats the flights as independent trials: within a plan they are (each its own
    turbulence seed); flights of several plans (repetitions, controllers, winds) are a mixture, and the
    interval is then narrower than one that allows for plans that differ (docs/batch.md)."""
    counts = pooled([(s.metrics.monte_carlo.flyable, s.metrics.monte_carlo.flights) for s in summaries
                     if s.metrics.monte_carlo is not None])
    if counts is None:
        return {"flights": 0, "flyable_flights": 0, "p_flyable": None, "p_flyable_low": None, "p_flyable_high": None}
    flyable, flights = counts
    low, high = wilson_interval(flyable, flights)
    return {"flights": flights, "flyable_flights": flyable, "p_flyable": flyable / flights, "p_flyable_low": low, "p_flyable_high": high}


def rates(summaries: Sequence[JobSummary], attribute: str, *, monte_carlo: bool = False) -> list[dict]:
    """Flyable rate per value of ``attribute`` (planner, controller, ...), in first-seen order; with
    ``monte_carlo`` also P(FLYABLE) over the group's flights (:func:`flight_counts`)."""
    groups: dict[str, list[JobSummary]] = defaultdict(list)
    for summary in summaries:
        groups[getattr(summary, attribute)].append(summary)
    table = []
    for name, members in groups.items():
        flyable = sum(s.verdict == FLYABLE for s in members)
        table.append({
            attribute: name, "jobs": len(members), "flyable": flyable,
            "not_flyable": sum(s.verdict == NOT_FLYABLE for s in members),
            "errors": sum(s.verdict == ERROR for s in members),
            "flyable_rate": flyable / len(members), "dominant_problem": dominant_problem(members),
            **(flight_counts(members) if monte_carlo else {}),
        })
    return table


def p_flyable_text(flyable: int, flights: int) -> str:
    """"0.80 (4 of 5 flights; 95 % Wilson interval 0.38–0.96)"; '–' without flights."""
    if not flights:
        return "–"
    return f"{flyable / flights:.2f} ({flyable} of {flights} flights; {interval_text(*wilson_interval(flyable, flights))})"


def _fmt(value, digits: int = 3) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.{digits}g}" if abs(value) < 1e4 else f"{value:.0f}"
    return html.escape(str(value))


def _page(title: str, body: str) -> str:
    return (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>\n{body}\n</body></html>\n"
    )


P_FLYABLE_HEADER = "P(FLYABLE) over the flights"


def _p_cell(row: dict) -> str:
    """The P(FLYABLE) cell of a rates row that has flight counts, else nothing."""
    return f"<td>{html.escape(p_flyable_text(row['flyable_flights'], row['flights']))}</td>" if "flights" in row else ""


def _rates_table(rows: list[dict], attribute: str) -> str:
    p_head = f"<th>{P_FLYABLE_HEADER}</th>" if rows and "flights" in rows[0] else ""
    head = (f"<tr><th>{attribute}</th><th>jobs</th><th>FLYABLE</th><th>NOT_FLYABLE</th><th>ERROR</th><th>flyable rate</th>{p_head}"
            "<th>dominant problem</th></tr>")
    body = "".join(
        f"<tr><td>{html.escape(r[attribute])}</td><td class=num>{r['jobs']}</td><td class=num>{r['flyable']}</td>"
        f"<td class=num>{r['not_flyable']}</td><td class=num>{r['errors']}</td><td class=num>{100 * r['flyable_rate']:.0f} %</td>"
        f"{_p_cell(r)}<td>{html.escape(r['dominant_problem'])}</td></tr>"
        for r in rows
    )
    return f"<table>{head}{body}</table>"


def _violations_text(summary: JobSummary) -> str:
    parts = [f"{column.replace('_', ' ')} ×{count}" for column, count in summary.metrics.violations if count]
    return ", ".join(parts) or "none"


def _job_table(summaries: Sequence[JobSummary], link_prefix: str, *, with_scenario: bool) -> str:
    monte_carlo = has_monte_carlo(summaries)
    columns = (["scenario"] if with_scenario else []) + ["planner", "controller", "aircraft", "wind", "seed", "verdict"]
    columns += ["P(FLYABLE) of the plan"] if monte_carlo else []
    columns += ["violations (sustained)", "cross-track RMS (m)", "min clearance (m)", "fitness", "termination", "report"]
    head = "<tr>" + "".join(f"<th>{c}</th>" for c in columns) + "</tr>"
    rows = []
    for s in summaries:
        m = s.metrics
        cells = [f"<td><a href='{html.escape(s.scenario)}/report.html'>{html.escape(s.scenario)}</a></td>"] if with_scenario else []
        cells += [f"<td>{html.escape(x)}</td>" for x in (s.planner, s.controller, s.aircraft, s.wind)]
        cells += [f"<td class=num>{s.repetition} ({s.seed})</td>", f"<td class='{s.verdict}'><b>{s.verdict}</b></td>"]
        if monte_carlo:
            mc = m.monte_carlo
            cells.append(f"<td>{html.escape(p_flyable_text(mc.flyable, mc.flights) if mc is not None else '–')}</td>")
        cells += [
            f"<td>{html.escape(_violations_text(s)) if m.error is None else html.escape(m.error)}</td>",
            f"<td class=num>{_fmt(m.cross_track_rms_m)}</td>", f"<td class=num>{_fmt(m.min_clearance_m)}</td>",
            f"<td class=num>{_fmt(m.fitness, 4)}</td>", f"<td>{_fmt(m.termination)}</td>",
            f"<td><a href='{html.escape(link_prefix + s.rel_dir)}/report.html'>report</a></td>",
        ]
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table>{head}{''.join(rows)}</table>"


# ---------------------------------------------------------------------------- scenario reports


def write_scenario_reports(out: Path, jobs: Sequence[JobSpec], summaries: Sequence[JobSummary]) -> None:
    """One ``OUT/<scenario>/report.html`` and ``.json`` per scenario that has finished jobs."""
    refs = {spec.scenario: spec.scenario_ref for spec in jobs}
    winds: dict[str, set] = defaultdict(set)
    for spec in jobs:
        winds[spec.scenario].add((spec.wind.speed_mps, math.radians(spec.wind.from_deg), spec.wind.turbulence))
    by_scenario: dict[str, list[JobSummary]] = defaultdict(list)
    for summary in summaries:
        by_scenario[summary.scenario].append(summary)
    for name, members in by_scenario.items():
        try:
            # one arrow when the scenario's jobs share one wind (the wind column of the job table says the rest)
            wind = next(iter(winds[name])) if len(winds[name]) == 1 else None
            write_scenario_report(out, name, refs[name], members, wind=wind)
        except Exception:
            logger.exception("could not write the report of scenario %s", name)


def scenario_report_dict(name: str, ref: str, summaries: Sequence[JobSummary]) -> dict:
    monte_carlo = has_monte_carlo(summaries)
    data = {
        "schema_version": 1,
        "scenario": name,
        "scenario_ref": ref,
        "jobs": [s.to_dict() | {"report": f"{s.rel_dir.split('/', 1)[1]}/report.html"} for s in summaries],
        "flyable_rate": sum(s.verdict == FLYABLE for s in summaries) / len(summaries),
        "per_planner": rates(summaries, "planner", monte_carlo=monte_carlo),
        "per_controller": rates(summaries, "controller", monte_carlo=monte_carlo),
        "refinement_per_planner": refinement_rates(summaries),
    }
    if monte_carlo:  # plans flown N > 1 times: P(FLYABLE) over all the scenario's flights
        data["flights"] = flight_counts(summaries)
    return data


def _flight_dir(out: Path, summary: JobSummary) -> Path:
    """The folder of the flight the figure shows: the job's own, or its worst flight's."""
    job_dir = out / summary.rel_dir
    mc = summary.metrics.monte_carlo
    return job_dir if mc is None else job_dir / mc.worst_folder


def write_scenario_report(out: Path, name: str, ref: str, summaries: Sequence[JobSummary], *, wind=None) -> Path:
    """``OUT/<name>/report.{json,html}``: the overlay figure (embedded), rates and the job table.

    ``wind`` is ``(speed_mps, from_rad, turbulence)`` for the figure's arrow, or None.
    """
    from pipeline.config.scenario import load_scenario  # noqa: PLC0415
    from pipeline.plots.batch import leaves_map, read_job_tracks, scenario_figure  # noqa: PLC0415

    folder = out / name
    data = scenario_report_dict(name, ref, summaries)
    tracks = [read_job_tracks(out / s.rel_dir, planner=s.planner, verdict=s.verdict, label=s.rel_dir, flight_dir=_flight_dir(out, s))
              for s in summaries]
    scenario = load_scenario(ref)
    image = base64.b64encode(scenario_figure(scenario, tracks, wind=wind)).decode("ascii")
    bounds = (scenario.terrain.x_bounds_m, scenario.terrain.y_bounds_m)
    outside = [s for s, t in zip(summaries, tracks) if leaves_map(t, *bounds)]
    data["jobs_leaving_the_map"] = [s.rel_dir.split("/", 1)[1] for s in outside]
    flyable = sum(s.verdict == FLYABLE for s in summaries)
    note = ("<p class=note>" + f"{len(outside)} of {len(summaries)} jobs leave the map (the terrain there is not part "
            "of the scenario): " + ", ".join(
                f"<a href='{html.escape(s.rel_dir.split('/', 1)[1])}/report.html'>{html.escape(s.planner)} seed {s.repetition}</a>"
                for s in outside) + ".</p>") if outside else ""
    body = (
        "<p><a href='../index.html'>all scenarios (batch index)</a></p>"
        f"<h1>Scenario {html.escape(name)}: {flyable} of {len(summaries)} jobs FLYABLE</h1>"
        f"<p>Scenario: <code>{html.escape(ref)}</code>.</p>{_flights_note(data.get('flights'))}{note}"
        f"<img alt='terrain with planned and flown paths' src='data:image/png;base64,{image}'>"
        "<h2>Flyable rate per planner</h2>" + _rates_table(data["per_planner"], "planner")
        + refinement_section(summaries)
        + "<h2>Flyable rate per controller</h2>" + _rates_table(data["per_controller"], "controller")
        + "<h2>Jobs</h2>" + _job_table(summaries, "../", with_scenario=False)
    )
    write_json_atomic(folder / "report.json", data)
    return write_text_atomic(folder / "report.html", _page(f"flightworthy: {name}", body))


def _flights_note(counts: dict | None) -> str:
    """A scenario page's line on P(FLYABLE) over all its flights (plans flown N > 1 times), else ''."""
    if not counts:
        return ""
    return (f"<p><b>P(FLYABLE) over its flights: {html.escape(p_flyable_text(counts['flyable_flights'], counts['flights']))}</b>. "
            "Each job flies its plan with independent turbulence seeds; the figure shows each job's worst flight, "
            "its report every flight.</p>")


# ---------------------------------------------------------------------------------- index page


def _index_flights_note(summaries: Sequence[JobSummary]) -> str:
    counts = flight_counts(summaries)
    rule = next((s for s in summaries if s.metrics.monte_carlo is not None), None)
    flights = rule.metrics.monte_carlo.flights if rule is not None else 0
    return (f"<p>Each job flew its plan {flights} times with independent turbulence seeds; a job's verdict is its plan's "
            f"(its report says the rule). P(FLYABLE) over all flights: "
            f"<b>{html.escape(p_flyable_text(counts['flyable_flights'], counts['flights']))}</b>.</p>")


def write_index(out: Path, jobs: Sequence[JobSpec], summaries: Sequence[JobSummary], *, interrupted: bool) -> Path:
    """``OUT/index.html``: per-scenario and per-planner/controller rates, then every job."""
    counts = Counter(s.verdict for s in summaries)
    monte_carlo = has_monte_carlo(summaries)
    scenarios = rates(summaries, "scenario", monte_carlo=monte_carlo)
    note = (f"<p class=note>Interrupted: {len(summaries)} of {len(jobs)} jobs finished; "
            "run the same command with --resume to complete the batch.</p>") if interrupted or len(summaries) < len(jobs) else ""
    scenario_rows = "".join(
        f"<tr><td><a href='{html.escape(r['scenario'])}/report.html'>{html.escape(r['scenario'])}</a></td>"
        f"<td class=num>{r['jobs']}</td><td class=num>{r['flyable']}</td><td class=num>{r['not_flyable']}</td>"
        f"<td class=num>{r['errors']}</td><td class=num>{100 * r['flyable_rate']:.0f} %</td>{_p_cell(r)}"
        f"<td>{html.escape(r['dominant_problem'])}</td></tr>"
        for r in scenarios
    )
    body = (
        f"<h1>flightworthy batch: {counts['FLYABLE']} FLYABLE, {counts['NOT_FLYABLE']} NOT_FLYABLE, {counts['ERROR']} ERROR "
        f"of {len(jobs)} jobs</h1>{note}{_index_flights_note(summaries) if monte_carlo else ''}"
        "<p>Per-job rows: <a href='summary.csv'>summary.csv</a>.</p>"
        "<h2>Scenarios</h2><table><tr><th>scenario</th><th>jobs</th><th>FLYABLE</th><th>NOT_FLYABLE</th><th>ERROR</th>"
        f"<th>flyable rate</th>{f'<th>{P_FLYABLE_HEADER}</th>' if monte_carlo else ''}<th>dominant problem</th></tr>{scenario_rows}</table>"
        "<h2>Flyable rate per planner</h2>" + _rates_table(rates(summaries, "planner", monte_carlo=monte_carlo), "planner")
        + refinement_section(summaries)
        + "<h2>Flyable rate per controller</h2>" + _rates_table(rates(summaries, "controller", monte_carlo=monte_carlo), "controller")
        + "<h2>All jobs</h2>" + _job_table(summaries, "", with_scenario=True)
    )
    return write_text_atomic(out / "index.html", _page("flightworthy batch", body))

