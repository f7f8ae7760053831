"""The HTML building blocks of a flyability report: a self-contained page (inline CSS, figures as
base64 PNG, no external reference) rendered from the ``report.json`` dict.

Units and formats come from the table of violation kinds (:mod:`pipeline.flyability.kinds`),
verdict colours from :mod:`pipeline.flyability.verdict`. Draws nothing itself: figures arrive as
PNG bytes.
"""

from __future__ import annotations

import base64
import html
import json
import math
from collections.abc import Mapping

from pipeline.flyability.kinds import SOURCES, kinds
from pipeline.flyability.kinds import kind as kind_of
from pipeline.flyability.log_part import judged_part_text
from pipeline.flyability.report import map_warnings
from pipeline.flyability.verdict import VERDICT_CELL_COLOURS, VERDICT_COLOURS

_DEG = 180.0 / math.pi

_CSS = """
body{font-family:-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:24px auto;max-width:1180px;color:#222;line-height:1.4}
h1.verdict{color:#fff;padding:12px 18px;border-radius:6px;margin:0 0 12px 0;font-size:26px}
h2{border-bottom:1px solid #ccc;padding-bottom:3px;margin-top:28px;font-size:19px}
table{border-collapse:collapse;margin:8px 0;font-size:13px}
th,td{border:1px solid #ccc;padding:4px 8px;text-align:right}
th{background:#f2f2f2} td.l,th.l{text-align:left}
tr.sustained td{background:#fde2e2} tr.transient td{background:#fff6d5}
figure{margin:14px 0} figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:13px;color:#555}
pre{background:#f6f6f6;padding:10px;overflow-x:auto;font-size:12px}
.muted{color:#666;font-size:13px}
ul.warnings li{color:#8a4b00} p.links{font-size:13px;margin:0 0 8px 0}
h1.verdict span.who{display:block;font-size:15px;font-weight:normal;margin-top:4px}
td.l ul{margin:0;padding-left:18px}
"""


def _fmt(value, digits: int = 4) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return html.escape(str(value))


def _user_value(kind: str, value) -> str:
    return kind_of(kind).text(value)


def _user_unit(kind: str) -> str:
    return kind_of(kind).display_unit


def _rows(pairs) -> str:
    return "".join(f"<tr><th class='l'>{html.escape(k)}</th><td class='l'>{v}</td></tr>" for k, v in pairs)


def _violations_table(report: dict) -> str:
    rows = []
    for source in SOURCES:
        for v in report["violations"][source]:
            kind = v["kind"] + (f" (hits the ground at {v['terrain_strike_t_s']:.2f} s)" if v.get("terrain_strike") else "")
            pos = ", ".join(f"{c:.0f}" for c in v["position_m"])
            rows.append(
                f"<tr class='{'sustained' if v['sustained'] else 'transient'}'>"
                f"<td class='l'>{source}</td><td class='l'>{html.escape(kind)}</td>"
                f"<td>{v['t_start_s']:.2f}</td><td>{v['t_end_s']:.2f}</td><td>{v['duration_s']:.2f}</td>"
                f"<td>{_user_value(v['kind'], v['worst'])}</td><td>{_user_value(v['kind'], v['limit'])}</td>"
                f"<td>{_user_value(v['kind'], v['margin'])}</td><td class='l'>{_user_unit(v['kind'])}</td>"
                f"<td class='l'>{'sustained' if v['sustained'] else 'transient'}</td><td class='l'>({pos})</td></tr>"
            )
    if not rows:
        return "<p>No violations.</p>"
    head = ("<tr><th class='l'>source</th><th class='l'>kind</th><th>start (s)</th><th>end (s)</th>"
            "<th>duration (s)</th><th>worst</th><th>limit</th><th>margin</th><th class='l'>unit</th>"
            "<th class='l'></th><th class='l'>start position (m)</th></tr>")
    return f"<table>{head}{''.join(rows)}</table>"


def _checks_table(report: dict) -> str:
    checks = {k: v for k, v in report["checks"].items() if v is not None}
    if not checks:
        return ""
    # each kind's extreme, in the summary's order (lower bounds first), in the kind's units
    extremes = [(kind_of(name).row_label, limit, kind_of(name).text) for name, limit in _kind_limits(checks)]
    lines = [
        ("samples", "samples", _fmt), ("duration (s)", "duration_s", _fmt), ("length (km)", "length_m", _km),
        *extremes,
        ("deviation measured from", "deviation_from", _fmt), ("kinds skipped", "skipped_kinds", _skipped),
        ("sustained violations", "sustained_violations", _fmt), ("transient exceedances", "transient_exceedances", _fmt),
        ("terrain strike at (s)", "terrain_strike_t_s", _fmt),
        ("tolerance (fraction of limit)", "tolerance", _fmt), ("derivatives", "derivative_method", _fmt),
        ("smoothing window (s)", "window_s", _fmt),
    ]
    head = "<tr><th class='l'></th>" + "".join(f"<th>{s}</th>" for s in checks) + "</tr>"
    body = "".join(
        f"<tr><th class='l'>{label}</th>" + "".join(f"<td>{fmt(c.get(key))}</td>" for c in checks.values()) + "</tr>"
        for label, key, fmt in lines
    )
    return f"<table>{head}{body}</table>"


def _kind_limits(checks: Mapping[str, Mapping]) -> list[tuple[str, str]]:
    """(kind, limit name) of the kinds whose extremes the checks' summaries hold, in their order."""
    by_limit = {k.limit: k.name for k in kinds()}
    keys = dict.fromkeys(key for c in checks.values() for key in c)
    return [(by_limit[key], key) for key in keys if key in by_limit]


def _km(value_m) -> str:
    return "–" if value_m is None else f"{value_m / 1000:.2f}"


def _skipped(skipped) -> str:
    if not skipped:
        return "none"
    return "<br>".join(f"{html.escape(str(name))}: {html.escape(str(why))}" for name, why in skipped.items())


def _limits_table(columns: Mapping[str, tuple[Mapping, str]]) -> str:
    """One line per kind, one column per set of limits and the check it judges (``(limits, source)``): an
    infinite limit (e.g. no corridor, null in report.json) is "none", a kind that does not apply to that
    check "–", a limit read from the airspeed flown (the load factor's, a flown turn's) says so; then the turn radius."""
    def cell(limits: Mapping, source: str, k) -> str:
        if not k.applies_to(source) or k.limit not in limits:
            return "–"
        # the load factor's stall boundary; a flown turn's radius at the bank limit
        if k.limit_from is not None and (not k.applies_to("planned") or (source == "flown" and limits.get("max_bank_rad"))):
            return "by the airspeed"
        return "none" if limits[k.limit] is None else k.text(limits[k.limit])

    rows = [("mode", [_fmt(c.get("mode")) for c, _ in columns.values()])]
    rows += [(k.row_label, [cell(c, source, k) for c, source in columns.values()]) for k in kinds()]
    rows.append(("min turn radius (m)", [_fmt(c.get("min_turn_radius_m")) for c, _ in columns.values()]))
    head = "<tr><th class='l'></th>" + "".join(f"<th>{html.escape(name)}</th>" for name in columns) + "</tr>"
    body = "".join(f"<tr><th class='l'>{html.escape(label)}</th>" + "".join(f"<td>{v}</td>" for v in values) + "</tr>"
                   for label, values in rows)
    return f"<table>{head}{body}</table>"


# tracking.json key -> (label, unit shown, scale from the key's unit), in sections in reading order.
# Keys not listed are shown by _auto_label (the unit read from the name's suffix): a new key is never lost.
_TRACKING_ROWS: dict[str, tuple[tuple[str, tuple[str, str, float]], ...]] = {
    "flight": (
        ("termination", ("termination", "", 1.0)), ("duration_s", ("flight duration", "s", 1.0)),
        ("path_length_m", ("planned path length", "km", 1e-3)), ("arc_length_flown_m", ("distance flown", "km", 1e-3)),
        ("goal_distance_m", ("distance to the goal at the end", "m", 1.0)),
        ("goal_radius_m", ("goal radius", "m", 1.0)), ("min_clearance_m", ("lowest height above ground", "m", 1.0)),
        ("max_abs_roll_rad", ("steepest bank angle", "deg", _DEG)),
        ("aircraft", ("aircraft", "", 1.0)), ("plant", ("simulation", "", 1.0)), ("controller", ("controller", "", 1.0)),
        ("wind_speed_mps", ("wind speed", "m/s", 1.0)), ("wind_from_deg", ("wind from", "deg", 1.0)),
        ("turbulence", ("turbulence", "", 1.0)),
    ),
    "tracking error": (
        ("cross_track_rms_m", ("distance to the path, RMS", "m", 1.0)),
        ("cross_track_max_m", ("distance to the path, max", "m", 1.0)),
        ("lateral_cross_track_rms_m", ("lateral error, RMS", "m", 1.0)),
        ("lateral_cross_track_max_m", ("lateral error, max", "m", 1.0)),
        ("vertical_cross_track_rms_m", ("vertical error, RMS", "m", 1.0)),
        ("vertical_cross_track_max_m", ("vertical error, max", "m", 1.0)),
    ),
    "controller and computing cost": (
        ("controller_rate_hz", ("controller rate", "Hz", 1.0)), ("plant_rate_hz", ("simulation rate", "Hz", 1.0)),
        ("log_rate_hz", ("log rate", "Hz", 1.0)), ("controller_steps", ("controller steps", "", 1.0)),
        ("solve_time_median_s", ("solve time, median", "ms", 1e3)),
        ("solve_time_p95_s", ("solve time, 95th percentile", "ms", 1e3)),
        ("solve_time_max_s", ("solve time, max", "ms", 1e3)), ("solver_failures", ("solver failures", "", 1.0)),
        ("fallbacks", ("fallbacks", "", 1.0)), ("fallbacks_shifted_plan", ("fallbacks: shifted previous plan", "", 1.0)),
        ("fallbacks_guidance_law", ("fallbacks: guidance law", "", 1.0)),
        ("wall_time_s", ("wall time of the flight", "s", 1.0)), ("real_time_factor", ("faster than real time", "x", 1.0)),
        ("cpu_time_s", ("CPU time of the flight", "s", 1.0)),
        ("cpu_real_time_factor", ("faster than real time (CPU)", "x", 1.0)),
        ("plant_cpu_s", ("CPU time in the simulation", "s", 1.0)), ("controller_cpu_s", ("CPU time in the controller", "s", 1.0)),
        ("plant_cpu_share", ("share of CPU: simulation", "%", 100.0)),
        ("controller_cpu_share", ("share of CPU: controller", "%", 100.0)),
        ("solver_cpu_share", ("share of CPU: solver", "%", 100.0)), ("loop_cpu_share", ("share of CPU: loop", "%", 100.0)),
        ("plant_only_cpu_real_time_factor", ("simulation alone, faster than real time (CPU)", "x", 1.0)),
    ),
}
_TRACKING_SKIPPED = {"schema_version", "scenario", "seed"}  # in the page's header and provenance already
_SUFFIX_UNITS = (("_rad", "deg", _DEG), ("_deg", "deg", 1.0), ("_mps", "m/s", 1.0), ("_hz", "Hz", 1.0),
                 ("_share", "%", 100.0), ("_s", "s", 1.0), ("_m", "m", 1.0))


def _auto_label(key: str) -> tuple[str, str, float]:
    """A readable row for a tracking key nobody listed: its unit from the name's suffix."""
    for suffix, unit, scale in _SUFFIX_UNITS:
        if key.endswith(suffix):
            return key[: -len(suffix)].replace("_", " "), unit, scale
    return key.replace("_", " "), "", 1.0


def _number(value, unit: str, scale: float) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return _fmt(value)
    if isinstance(value, int) and scale == 1.0:
        return f"{value:d}"
    shown = value * scale
    if unit == "km":
        return f"{shown:.2f}"
    return f"{shown:.3g}" if abs(shown) < 100 else f"{shown:.0f}"


def _code_table(codes: Mapping) -> str:
    return ", ".join(f"{html.escape(str(k))} {html.escape(str(v))}" for k, v in codes.items())


def _tracking_tables(tracking: Mapping) -> str:
    """The tracking summary in words and people's units (km, deg, ms, %), one table per section."""
    listed = {key for rows in _TRACKING_ROWS.values() for key, _ in rows}
    rest = tuple((k, _auto_label(k)) for k, v in tracking.items()
                 if k not in listed and k not in _TRACKING_SKIPPED and not isinstance(v, (Mapping, list)))
    parts = []
    for section, rows in (*_TRACKING_ROWS.items(), ("other", rest)):
        cells = [(label, f"{_number(tracking[key], unit, scale)}{' ' + unit if unit else ''}")
                 for key, (label, unit, scale) in rows if tracking.get(key) is not None]
        if cells:
            parts.append(f"<p class='muted'>{section}</p><table>" + _rows(cells) + "</table>")
    codes = [f"{name.replace('_', ' ')}: {_code_table(v)}" for name, v in tracking.items() if isinstance(v, Mapping)]
    if codes:
        parts.append("<p class='muted'>" + "<br>".join(codes) + "</p>")
    return "".join(parts) or "<p class='muted'>none</p>"


def _links(links) -> str:
    if not links:
        return ""
    items = " · ".join(f"<a href='{html.escape(href)}'>{html.escape(text)}</a>" for text, href in links)
    return f"<p class='links'>{items}</p>"


def _flat_table(mapping: Mapping) -> str:
    pairs = [(k, _fmt(v)) for k, v in mapping.items() if not isinstance(v, (Mapping, list))]
    return "<table>" + _rows(pairs) + "</table>" if pairs else "<p class='muted'>none</p>"


def _refinement_table(record: Mapping) -> str:
    """Raw vs refined: the planned check of the planner's own path and of the path flown, and the refinement's record."""
    def plan_cell(summary) -> str:
        if not isinstance(summary, Mapping):
            return "–"
        found = ", ".join(f"{kind} ×{count}" for kind, count in (summary.get("violations") or {}).items()) or "none"
        return f"{'FLYABLE' if summary.get('flyable') else 'NOT_FLYABLE'} (sustained: {html.escape(found)})"

    rows = [("method", _fmt(record.get("method"))), ("status", _fmt(record.get("status"))),
            ("message", _fmt(record.get("message"))), ("iterations", _fmt(record.get("iterations"))),
            ("time (s)", _fmt(record.get("wall_time_s"))),
            ("length raw → flown (m)", f"{_fmt(record.get('raw_length_m'))} → {_fmt(record.get('length_m'))}"),
            ("raw plan, planned check", plan_cell(record.get("raw_planned"))),
            ("flown plan, planned check", plan_cell(record.get("refined_planned")))]
    return "<table>" + "".join(f"<tr><th>{html.escape(k)}</th><td>{v}</td></tr>" for k, v in rows) + "</table>"


FLIGHT_TABLE_OPEN = 20  # a plan's table of flights is shown open up to this many rows, folded beyond


def _figure(caption: str, png: bytes) -> str:
    data = base64.b64encode(png).decode("ascii")
    return (f"<figure><img alt='{html.escape(caption)}' src='data:image/png;base64,{data}'>"
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def _monte_carlo_section(record: Mapping, figure: bytes | None) -> str:
    """A plan flown N times: P(FLYABLE) with its interval and rule, the tracks, a row per flight linking its report."""
    interval = record["interval"]
    worst = record["worst"]
    parts = [f"<h2>{record['flights']} flights of this plan in turbulence</h2>",
             f"<p><b>P(FLYABLE) = {record['p_flyable']:.2f}</b> ({record['flyable']} of {record['flights']} flights FLYABLE), "
             f"{100 * interval['confidence']:.0f} % Wilson score interval {interval['low']:.2f}–{interval['high']:.2f}. "
             f"Verdict rule: {html.escape(record['rule'])}. Every flight flies the same plan with its own turbulence seed.</p>"]
    if figure is not None:
        parts.append(_figure(f"the {record['flights']} flights over the terrain, coloured by verdict; the worst thick", figure))
    head = ("<tr><th>flight</th><th>turbulence seed</th><th class='l'>verdict</th><th class='l'>termination</th>"
            "<th>sustained violations (s)</th><th>max cross-track (m)</th></tr>")
    rows = "".join(
        f"<tr><td class='l'><a href='{html.escape(f['folder'])}/report.html'>{html.escape(f['folder'])}</a></td>"
        f"<td>{f['seed']}</td><td class='l' style='color:{VERDICT_COLOURS.get(f['verdict'], '#444')}'><b>{html.escape(f['verdict'])}</b></td>"
        f"<td class='l'>{_fmt(f['termination'])}</td><td>{_fmt(f['sustained_violation_s'], 3)}</td>"
        f"<td>{_fmt(f['cross_track_max_m'], 3)}</td></tr>"
        for f in record["seeds"])
    opened = " open" if record["flights"] <= FLIGHT_TABLE_OPEN else ""
    parts.append(f"<details{opened}><summary>every flight</summary><table>{head}{rows}</table></details>")
    parts.append(f"<p class='muted'>The violations, checks, figures and tracking below are the worst flight's "
                 f"(<a href='{html.escape(worst['folder'])}/report.html'>{html.escape(worst['folder'])}</a>, turbulence seed "
                 f"{worst['seed']}; ranked: {html.escape(worst['ranked_by'])}).</p>")
    return "".join(parts)


def wind_text(speed_mps, from_deg, turbulence) -> str:
    """"wind 6 m/s from 270°, moderate turbulence", "calm", "calm, light turbulence"."""
    turbulent = bool(turbulence) and turbulence != "none"
    if speed_mps:
        text = f"wind {float(speed_mps):g} m/s from {float(from_deg) % 360:.0f}°"
    else:
        text = "calm"
    return f"{text}, {turbulence} turbulence" if turbulent else text


def page_identity(report: Mapping) -> tuple[str, list[str]]:
    """What a report is about: its scenario, and the job's planner, controller (when flown), aircraft,
    wind and seed, each where the report knows it: the plan's record, the flight's tracking summary,
    a batch job's record, the scenario's settings."""
    settings = (report.get("provenance") or {}).get("settings") or {}
    job = (report.get("batch") or {}).get("job") or {}
    tracking = report.get("tracking") or {}
    scenario = report.get("scenario") or job.get("scenario") or "job"
    parts = []
    planner = (report.get("planner") or {}).get("name") or job.get("planner")
    if planner:
        parts.append(str(planner))
    flown = "controller" in tracking or report.get("basis") == "flown"
    controller = tracking.get("controller") or job.get("controller")
    if controller and flown:
        parts.append(str(controller))
    aircraft = tracking.get("aircraft") or job.get("aircraft") or (settings.get("aircraft") or {}).get("name")
    if aircraft:
        parts.append(str(aircraft))
    if "wind_speed_mps" in tracking:
        parts.append(wind_text(tracking["wind_speed_mps"], tracking.get("wind_from_deg", 0.0), tracking.get("turbulence")))
    elif job.get("wind") or settings.get("wind"):
        wind = job.get("wind") or settings["wind"]
        parts.append(wind_text(wind.get("speed_mps"), wind.get("from_deg", 0.0), wind.get("turbulence")))
    seed = report.get("seed") if report.get("seed") is not None else job.get("seed")
    if seed is not None:
        parts.append(f"seed {seed}")
    return str(scenario), parts


def _planned_air_table(air: Mapping) -> str:
    """The plan judged in the wind beside the same plan in calm air: verdict and reasons of each."""
    calm, windy = air.get("planned_in_calm_air"), air.get("planned_in_wind")
    if not calm or not windy:
        return ""
    wind_x, wind_y = (air.get("wind_mps") or (0.0, 0.0))[:2]
    head = (f"<tr><th class='l'></th><th class='l'>in the wind ({math.hypot(wind_x, wind_y):.1f} m/s)</th>"
            "<th class='l'>in calm air</th></tr>")

    def verdict(record) -> str:
        name = "FLYABLE" if record.get("flyable") else "NOT_FLYABLE"
        return f"<td class='l' style='background:{VERDICT_CELL_COLOURS[name]}'><b>{name}</b></td>"

    def reasons(record) -> str:
        if record.get("flyable"):  # a plan judged alone has one note for a reason: no violation
            return "<td class='l'>within the planning limits</td>"
        return "<td class='l'><ul>" + "".join(f"<li>{html.escape(r)}</li>" for r in record.get("reasons", [])) + "</ul></td>"

    return (f"<table>{head}<tr><th class='l'>planned check</th>{verdict(windy)}{verdict(calm)}</tr>"
            f"<tr><th class='l'>reasons</th>{reasons(windy)}{reasons(calm)}</tr></table>")


def _air_section(report: Mapping) -> str:
    """The air the job met: the wind and turbulence, what the flight is judged by, and the plan in the wind beside calm air."""
    air = report.get("air")
    if not air:
        return ""
    tracking = report.get("tracking") or {}
    settings = (report.get("provenance") or {}).get("settings") or {}
    if "wind_speed_mps" in tracking:
        wind = wind_text(tracking["wind_speed_mps"], tracking.get("wind_from_deg", 0.0), tracking.get("turbulence"))
    else:
        w = settings.get("wind") or {}
        wind = wind_text(w.get("speed_mps"), w.get("from_deg", 0.0), w.get("turbulence"))
    east, north = (round(float(c), 1) + 0.0 for c in (air.get("wind_mps") or (0.0, 0.0))[:2])  # + 0.0: no "-0.0"
    windy = bool(east or north)
    lines = [f"{wind[0].upper()}{wind[1:]}" + (f" (map axes: {east:.1f} m/s east, {north:.1f} m/s north)" if windy else "")
             + "; the plan is timed at its airspeed" + (" through the steady wind." if windy else ".")]
    if report.get("checks", {}).get("flown") is not None:
        window = air.get("energy_window_s")
        lines.append("The flight is judged by the airframe's own limits (bank, airspeed, load factor and the climb "
                     "through the air"
                     + (f", read from the rate of energy height over {window:.1f} s" if window else "")
                     + "), the plan by the planning limits.")
    return "<h2>Air</h2><p>" + " ".join(html.escape(x) for x in lines) + "</p>" + _planned_air_table(air)


def render_html(report: dict, figures: Mapping[str, bytes] | None = None, *, links=(),
                monte_carlo_figure: bytes | None = None) -> str:
    """The report as one HTML page; figures are embedded as ``data:image/png;base64`` images.

    ``links``: ``(text, relative href)`` pairs shown above the verdict (a batch job's scenario and index).
    A plan flown N times (``report["monte_carlo"]``) gets its section, with ``monte_carlo_figure``, after the reasons.
    """
    verdict = report["verdict"]
    scenario, who = page_identity(report)
    title = f"{verdict} — {scenario}" + "".join(f" · {part}" for part in who)
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
        _links(links),
        f"<h1 class='verdict' style='background:{VERDICT_COLOURS.get(verdict, '#444')}'>{html.escape(verdict)} — "
        f"{html.escape(scenario)}<span class='who'>{html.escape(' · '.join(who))}</span></h1>",
        f"<p><b>Judged on:</b> {html.escape(str(report.get('basis')))} trajectory. "
        f"<b>Diagnosis:</b> {html.escape(str(report.get('diagnosis') or '–'))}.</p>",
    ]
    part = judged_part_text(report.get("judged_part"))
    if part:
        parts.append(f"<p><b>Flight log:</b> {html.escape(part)}.</p>")
    if report["reasons"]:  # one grouped reason per line; every interval is in the violations table
        parts.append("<ul class='reasons'>" + "".join(f"<li>{html.escape(r)}</li>" for r in report["reasons"]) + "</ul>")
    warnings = map_warnings(report)
    if warnings:
        parts.append("<ul class='warnings'>" + "".join(f"<li>{html.escape(w)}</li>" for w in warnings) + "</ul>")
    if report.get("monte_carlo"):
        parts.append(_monte_carlo_section(report["monte_carlo"], monte_carlo_figure))
    parts.append(
        f"<p class='muted'>seed {_fmt(report.get('seed'))} · termination {_fmt(report.get('termination'))} · "
        f"planned path timed at {_fmt(report.get('planned_speed_mps'))} m/s · sustained when at least "
        f"{_fmt(report.get('min_duration_s'))} s</p>"
    )
    if "error" in report:
        err = report["error"]
        parts.append(f"<h2>Error ({html.escape(str(err.get('stage')))})</h2><p>{html.escape(str(err.get('message')))}</p>")
        if err.get("traceback"):
            parts.append(f"<pre>{html.escape(err['traceback'])}</pre>")
    parts.append("<h2>Violations</h2>" + _violations_table(report))
    parts.append(_air_section(report))
    if report.get("refinement"):
        parts.append("<h2>Refinement</h2>" + _refinement_table(report["refinement"]))
    if any(report["checks"].values()):
        parts.append("<h2>Checks</h2>" + _checks_table(report))
    if report.get("limits"):
        # the plan is judged by the planning limits, the flight by the airframe's own (docs/flyability.md)
        columns = {"the plan (planning limits)": (report["limits"], "planned")}
        aircraft = (report.get("air") or {}).get("aircraft_limits")
        if aircraft and (report.get("checks") or {}).get("flown") is not None:
            columns["the flight (the airframe's own)"] = (aircraft, "flown")
        parts.append("<h2>Limits judged by</h2>" + _limits_table(columns))
        planning = report.get("planning_limits")
        if planning and planning != report["limits"]:
            parts.append("<p class='muted'>the planner used other limits:</p>" + _limits_table({"planner": (planning, "planned")}))
    for caption, png in (figures or {}).items():
        parts.append(_figure(caption, png))
    if report.get("tracking"):
        parts.append("<h2>Tracking</h2>" + _tracking_tables(report["tracking"]))
    if report.get("planner"):
        planner = report["planner"]
        parts.append("<h2>Planner</h2>" + _flat_table(planner))
        if isinstance(planner.get("fitness"), Mapping):
            parts.append("<p class='muted'>fitness terms</p>" + _flat_table(planner["fitness"]))
    prov = report.get("provenance", {})
    parts.append("<h2>Provenance</h2>" + _flat_table({
        **{f"{k} version": v for k, v in prov.get("versions", {}).items()},
        "python": prov.get("python"), "platform": prov.get("platform"), "created (UTC)": prov.get("created_utc"),
        "scenario": (prov.get("scenario") or {}).get("name"), "scenario source": (prov.get("scenario") or {}).get("source"),
        "schema version": report.get("schema_version"),
    }))
    if prov.get("settings"):
        parts.append("<details><summary>resolved settings</summary><pre>"
                     + html.escape(json.dumps(prov["settings"], indent=2)) + "</pre></details>")
    parts.append("</body></html>\n")
    return "".join(parts)
