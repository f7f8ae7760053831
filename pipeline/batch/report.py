"""The batch's HTML and JSON: ``OUT/index.html`` and ``OUT/<scenario>/report.{html,json}``.

A scenario report gathers every job of the scenario: the overlay figure of
:mod:`pipeline.plots.batch`, a job table linking each job's own report, and the flyable rate per
planner and per controller with the dominant problem (the column of summary.csv that the most
not-FLYABLE jobs of the group have, or the termination reason of flights that did not reach the
goal).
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


def rates(summaries: Sequence[JobSummary], attribute: str) -> list[dict]:
    """Flyable rate per value of ``attribute`` (planner, controller, ...), in first-seen order."""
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
        })
    return table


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


def _rates_table(rows: list[dict], attribute: str) -> str:
    head = f"<tr><th>{attribute}</th><th>jobs</th><th>FLYABLE</th><th>NOT_FLYABLE</th><th>ERROR</th><th>flyable rate</th><th>dominant problem</th></tr>"
    body = "".join(
        f"<tr><td>{html.escape(r[attribute])}</td><td class=num>{r['jobs']}</td><td class=num>{r['flyable']}</td>"
        f"<td class=num>{r['not_flyable']}</td><td class=num>{r['errors']}</td><td class=num>{100 * r['flyable_rate']:.0f} %</td>"
        f"<td>{html.escape(r['dominant_problem'])}</td></tr>"
        for r in rows
    )
    return f"<table>{head}{body}</table>"


def _violations_text(summary: JobSummary) -> str:
    parts = [f"{column.replace('_', ' ')} ×{count}" for column, count in summary.metrics.violations if count]
    return ", ".join(parts) or "none"


def _job_table(summaries: Sequence[JobSummary], link_prefix: str, *, with_scenario: bool) -> str:
    columns = (["scenario"] if with_scenario else []) + ["planner", "controller", "aircraft", "wind", "seed", "verdict",
                                                          "violations (sustained)", "cross-track RMS (m)", "min clearance (m)",
                                                          "fitness", "termination", "report"]
    head = "<tr>" + "".join(f"<th>{c}</th>" for c in columns) + "</tr>"
    rows = []
    for s in summaries:
        m = s.metrics
        cells = [f"<td><a href='{html.escape(s.scenario)}/report.html'>{html.escape(s.scenario)}</a></td>"] if with_scenario else []
        cells += [f"<td>{html.escape(x)}</td>" for x in (s.planner, s.controller, s.aircraft, s.wind)]
        cells += [
            f"<td class=num>{s.repetition} ({s.seed})</td>", f"<td class='{s.verdict}'><b>{s.verdict}</b></td>",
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
    return {
        "schema_version": 1,
        "scenario": name,
        "scenario_ref": ref,
        "jobs": [s.to_dict() | {"report": f"{s.rel_dir.split('/', 1)[1]}/report.html"} for s in summaries],
        "flyable_rate": sum(s.verdict == FLYABLE for s in summaries) / len(summaries),
        "per_planner": rates(summaries, "planner"),
        "per_controller": rates(summaries, "controller"),
        "refinement_per_planner": refinement_rates(summaries),
    }


def write_scenario_report(out: Path, name: str, ref: str, summaries: Sequence[JobSummary], *, wind=None) -> Path:
    """``OUT/<name>/report.{json,html}``: the overlay figure (embedded), rates and the job table.

    ``wind`` is ``(speed_mps, from_rad, turbulence)`` for the figure's arrow, or None.
    """
    from pipeline.config.scenario import load_scenario  # noqa: PLC0415
    from pipeline.plots.batch import leaves_map, read_job_tracks, scenario_figure  # noqa: PLC0415

    folder = out / name
    data = scenario_report_dict(name, ref, summaries)
    tracks = [read_job_tracks(out / s.rel_dir, planner=s.planner, verdict=s.verdict, label=s.rel_dir) for s in summaries]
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
        f"<p>Scenario: <code>{html.escape(ref)}</code>.</p>{note}"
        f"<img alt='terrain with planned and flown paths' src='data:image/png;base64,{image}'>"
        "<h2>Flyable rate per planner</h2>" + _rates_table(data["per_planner"], "planner")
        + refinement_section(summaries)
        + "<h2>Flyable rate per controller</h2>" + _rates_table(data["per_controller"], "controller")
        + "<h2>Jobs</h2>" + _job_table(summaries, "../", with_scenario=False)
    )
    write_json_atomic(folder / "report.json", data)
    return write_text_atomic(folder / "report.html", _page(f"flightworthy: {name}", body))


# ---------------------------------------------------------------------------------- index page


def write_index(out: Path, jobs: Sequence[JobSpec], summaries: Sequence[JobSummary], *, interrupted: bool) -> Path:
    """``OUT/index.html``: per-scenario and per-planner/controller rates, then every job."""
    counts = Counter(s.verdict for s in summaries)
    scenarios = rates(summaries, "scenario")
    note = (f"<p class=note>Interrupted: {len(summaries)} of {len(jobs)} jobs finished; "
            "run the same command with --resume to complete the batch.</p>") if interrupted or len(summaries) < len(jobs) else ""
    scenario_rows = "".join(
        f"<tr><td><a href='{html.escape(r['scenario'])}/report.html'>{html.escape(r['scenario'])}</a></td>"
        f"<td class=num>{r['jobs']}</td><td class=num>{r['flyable']}</td><td class=num>{r['not_flyable']}</td>"
        f"<td class=num>{r['errors']}</td><td class=num>{100 * r['flyable_rate']:.0f} %</td><td>{html.escape(r['dominant_problem'])}</td></tr>"
        for r in scenarios
    )
    body = (
        f"<h1>flightworthy batch: {counts['FLYABLE']} FLYABLE, {counts['NOT_FLYABLE']} NOT_FLYABLE, {counts['ERROR']} ERROR "
        f"of {len(jobs)} jobs</h1>{note}"
        "<p>Per-job rows: <a href='summary.csv'>summary.csv</a>.</p>"
        "<h2>Scenarios</h2><table><tr><th>scenario</th><th>jobs</th><th>FLYABLE</th><th>NOT_FLYABLE</th><th>ERROR</th>"
        f"<th>flyable rate</th><th>dominant problem</th></tr>{scenario_rows}</table>"
        "<h2>Flyable rate per planner</h2>" + _rates_table(rates(summaries, "planner"), "planner")
        + refinement_section(summaries)
        + "<h2>Flyable rate per controller</h2>" + _rates_table(rates(summaries, "controller"), "controller")
        + "<h2>All jobs</h2>" + _job_table(summaries, "", with_scenario=True)
    )
    return write_text_atomic(out / "index.html", _page("flightworthy batch", body))

