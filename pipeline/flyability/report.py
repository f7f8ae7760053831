"""The flyability report of one job: ``report.json`` (DESIGN §6) and a self-contained ``report.html``.

* :func:`build_report` assembles the JSON-ready dict from the checks, the verdict and what the job
  knows (scenario, planner terms, tracking, termination, seed);
* :func:`error_report` is the report of a job that failed (verdict ``ERROR``, message, traceback);
* :func:`write_report` writes ``report.json`` and ``report.html`` (figures embedded as base64 PNG,
  inline CSS, no external reference) atomically;
* :func:`make_check_report` checks, decides and draws (returns report, HTML, checks, verdict);
  :func:`write_check_report` also writes; the ``plan`` and ``fly`` commands' ``--report`` call
  :func:`write_plan_report` and :func:`write_flight_report`.

Units in ``report.json`` are SI and radians (``unit`` says which per violation); the HTML shows
angles in degrees.
"""

from __future__ import annotations

import base64
import dataclasses
import datetime
import html
import math
import platform
import sys
import traceback as traceback_module
from importlib import metadata
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from pipeline.flyability.checker import DEFAULT_MIN_DURATION_S, FLOWN_TOLERANCE, CheckResult, Violation, check
from pipeline.errors import ConfigError
from pipeline.io import write_json_atomic, write_text_atomic
from pipeline.flyability.limits import Limits
from pipeline.flyability.trajectory import Trajectory
from pipeline.flyability.verdict import ERROR, FLYABLE, Verdict, decide

SCHEMA_VERSION = 1
VERSIONED_PACKAGES = ("flightworthy", "numpy", "scipy", "matplotlib", "jsbsim", "casadi")
VERDICT_COLOURS = {"FLYABLE": "#1a7f37", "NOT_FLYABLE": "#c62828", "ERROR": "#6a1b9a"}


# ----------------------------------------------------------------------------------------------
# JSON


def json_safe(value):
    """Plain JSON types; non-finite floats become None (files are written with ``allow_nan=False``)."""
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    if hasattr(value, "value") and isinstance(value.value, str):  # enums such as Termination
        return value.value
    return str(value)


def violation_record(violation: Violation) -> dict:
    """One violation as in ``report.json``."""
    return {
        "kind": violation.kind,
        "t_start_s": violation.t_start_s,
        "t_end_s": violation.t_end_s,
        "duration_s": violation.duration_s,
        "worst": violation.worst,
        "limit": violation.limit,
        "margin": violation.margin,
        "unit": violation.unit,
        "sustained": violation.sustained,
        "position_m": list(violation.start_position_m),
        "terrain_strike": violation.terrain_strike,
        "terrain_strike_t_s": violation.terrain_strike_t_s,
    }


def limits_record(limits: Limits) -> dict:
    return {
        "mode": limits.mode,
        "max_curvature_per_m": limits.max_curvature_per_m,
        "min_turn_radius_m": 1.0 / limits.max_curvature_per_m if limits.max_curvature_per_m > 0 else None,
        "max_climb_rad": limits.max_climb_rad,
        "max_descent_rad": limits.max_descent_rad,
        "min_clearance_m": limits.min_clearance_m,
        "planning_margin": limits.planning_margin,
    }


def provenance(scenario=None) -> dict:
    """Versions, interpreter, platform, time and the scenario's name, source and resolved settings."""
    versions = {}
    for name in VERSIONED_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    out = {
        "versions": versions,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    if scenario is not None:
        out["scenario"] = {"name": getattr(scenario, "name", None), "source": getattr(scenario, "source", None)}
        to_dict = getattr(scenario, "to_dict", None)
        out["settings"] = to_dict() if callable(to_dict) else None
    return out


def tracking_from_trajectory(flown: Trajectory | None) -> dict:
    """Cross-track RMS / max from a trajectory's ``cross_track_m`` (used when no summary is given)."""
    if flown is None or flown.cross_track_m is None:
        return {}
    e = flown.cross_track_m
    return {"cross_track_rms_m": float(np.sqrt(np.mean(e**2))), "cross_track_max_m": float(np.max(np.abs(e)))}


def build_report(
    *,
    verdict: Verdict,
    limits: Limits | None = None,
    planned: CheckResult | None = None,
    flown: CheckResult | None = None,
    scenario=None,
    tracking: Mapping | None = None,
    termination: str | None = None,
    seed: int | None = None,
    planner: Mapping | None = None,
    speed_mps: float | None = None,
    error: Mapping | None = None,
    extra: Mapping | None = None,
) -> dict:
    """The ``report.json`` dict (DESIGN §6), JSON-safe.

    ``planner`` holds what ``path.json`` says about the plan (``name``, ``fitness`` terms,
    ``evaluations``, ``seed``); ``tracking`` is the flight's tracking summary; ``speed_mps`` the
    speed the planned path was time-parameterized at; ``error`` {``message``, ``traceback``, ``stage``}
    for ERROR reports.
    """
    checks = {"planned": planned, "flown": flown}
    report = {
        "schema_version": SCHEMA_VERSION,
        "verdict": verdict.verdict,
        "reasons": list(verdict.reasons),
        "basis": verdict.basis,
        "diagnosis": verdict.diagnosis,
        "scenario": getattr(scenario, "name", None),
        "seed": seed,
        "termination": termination,
        "limits": limits_record(limits) if limits is not None else None,
        "violations": {
            source: [violation_record(v) for v in c.violations] if c is not None else []
            for source, c in checks.items()
        },
        "checks": {source: c.summary() if c is not None else None for source, c in checks.items()},
        "min_duration_s": next((c.min_duration_s for c in checks.values() if c is not None), None),
        "planned_speed_mps": speed_mps,
        "tracking": dict(tracking or {}),
        "planner": dict(planner or {}),
        "provenance": provenance(scenario),
    }
    if error is not None:
        report["error"] = dict(error)
    if extra:
        report.update(extra)
    return json_safe(report)


def error_report(
    error: BaseException | str,
    *,
    scenario=None,
    stage: str = "unknown",
    seed: int | None = None,
    traceback_text: str | None = None,
    limits: Limits | None = None,
) -> dict:
    """The report of a failed job: verdict ERROR, the error's message and traceback."""
    if isinstance(error, BaseException):
        message = f"{type(error).__name__}: {error}"
        if traceback_text is None:
            traceback_text = "".join(traceback_module.format_exception(error))
    else:
        message = str(error)
    verdict = decide(error=f"{stage} failed: {message}")
    return build_report(
        verdict=verdict, scenario=scenario, seed=seed, limits=limits,
        error={"stage": stage, "message": message, "traceback": traceback_text},
    )


# ----------------------------------------------------------------------------------------------
# HTML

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
"""


def _fmt(value, digits: int = 4) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return html.escape(str(value))


def _deg(value) -> str:
    return "–" if value is None else f"{math.degrees(value):.2f}"


def _user_value(kind: str, value) -> str:
    return _deg(value) if kind in ("climb", "descent") else _fmt(value)


def _user_unit(kind: str) -> str:
    return {"curvature": "1/m", "climb": "deg", "descent": "deg", "clearance": "m"}[kind]


def _rows(pairs) -> str:
    return "".join(f"<tr><th class='l'>{html.escape(k)}</th><td class='l'>{v}</td></tr>" for k, v in pairs)


def _violations_table(report: dict) -> str:
    rows = []
    for source in ("planned", "flown"):
        for v in report["violations"][source]:
            kind = v["kind"] + (" (terrain strike)" if v.get("terrain_strike") else "")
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
    lines = [
        ("samples", "samples", _fmt), ("duration (s)", "duration_s", _fmt), ("length (m)", "length_m", _fmt),
        ("min clearance (m)", "min_clearance_m", _fmt), ("max curvature (1/m)", "max_curvature_per_m", _fmt),
        ("max climb (deg)", "max_climb_rad", _deg), ("max descent (deg)", "max_descent_rad", _deg),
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


def _limits_table(limits: dict | None) -> str:
    if not limits:
        return ""
    return "<table>" + _rows([
        ("mode", _fmt(limits["mode"])),
        ("max curvature (1/m)", _fmt(limits["max_curvature_per_m"])),
        ("min turn radius (m)", _fmt(limits["min_turn_radius_m"])),
        ("max climb (deg)", _deg(limits["max_climb_rad"])),
        ("max descent (deg)", _deg(limits["max_descent_rad"])),
        ("min clearance (m)", _fmt(limits["min_clearance_m"])),
    ]) + "</table>"


def _flat_table(mapping: Mapping) -> str:
    pairs = [(k, _fmt(v)) for k, v in mapping.items() if not isinstance(v, (Mapping, list))]
    return "<table>" + _rows(pairs) + "</table>" if pairs else "<p class='muted'>none</p>"


def render_html(report: dict, figures: Mapping[str, bytes] | None = None) -> str:
    """The report as one HTML page; figures are embedded as ``data:image/png;base64`` images."""
    verdict = report["verdict"]
    title = f"{verdict} — {report.get('scenario') or 'job'}"
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1 class='verdict' style='background:{VERDICT_COLOURS.get(verdict, '#444')}'>{html.escape(title)}</h1>",
        f"<p><b>Judged on:</b> {html.escape(str(report.get('basis')))} trajectory. "
        f"<b>Diagnosis:</b> {html.escape(str(report.get('diagnosis') or '–'))}.</p>",
    ]
    if report["reasons"]:
        parts.append("<ul>" + "".join(f"<li>{html.escape(r)}</li>" for r in report["reasons"]) + "</ul>")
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
    if any(report["checks"].values()):
        parts.append("<h2>Checks</h2>" + _checks_table(report))
    if report.get("limits"):
        parts.append("<h2>Limits judged by</h2>" + _limits_table(report["limits"]))
        planning = report.get("planning_limits")
        if planning and planning != report["limits"]:
            parts.append("<p class='muted'>the planner used other limits:</p>" + _limits_table(planning))
    for caption, png in (figures or {}).items():
        data = base64.b64encode(png).decode("ascii")
        parts.append(f"<figure><img alt='{html.escape(caption)}' src='data:image/png;base64,{data}'>"
                     f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    if report.get("tracking"):
        parts.append("<h2>Tracking</h2>" + _flat_table(report["tracking"]))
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
        import json

        parts.append("<details><summary>resolved settings</summary><pre>"
                     + html.escape(json.dumps(prov["settings"], indent=2)) + "</pre></details>")
    parts.append("</body></html>\n")
    return "".join(parts)


def write_report(out_dir: str | Path, report: dict, figures: Mapping[str, bytes] | None = None) -> dict[str, Path]:
    """Write ``report.json`` and ``report.html`` into ``out_dir``; returns their paths."""
    out = Path(out_dir)
    json_path = write_json_atomic(out / "report.json", report)
    html_path = write_text_atomic(out / "report.html", render_html(report, figures))
    return {"json": json_path, "html": html_path}


# ----------------------------------------------------------------------------------------------
# one-call entry points


@dataclass(frozen=True)
class CheckedReport:
    """A report made but not written: the dict, its HTML page, the checks and the verdict."""

    report: dict
    html: str
    planned: CheckResult | None
    flown: CheckResult | None
    verdict: Verdict

    def write(self, out_dir: str | Path) -> dict[str, Path]:
        """Write ``report.json`` and ``report.html`` into ``out_dir``."""
        out = Path(out_dir)
        return {"json": write_json_atomic(out / "report.json", self.report),
                "html": write_text_atomic(out / "report.html", self.html)}


def make_check_report(
    *,
    terrain,
    limits: Limits,
    planned: Trajectory | None = None,
    flown: Trajectory | None = None,
    scenario=None,
    termination: str | None = None,
    tracking: Mapping | None = None,
    seed: int | None = None,
    planner: Mapping | None = None,
    speed_mps: float | None = None,
    min_duration_s: float = DEFAULT_MIN_DURATION_S,
    flown_tolerance: float = FLOWN_TOLERANCE,
    figures: bool = True,
) -> CheckedReport:
    """Check the planned and/or flown trajectory, decide and draw: the whole report, not yet written.

    ``termination`` is the flight's termination value (``"goal_reached"``, ...); without a flown
    trajectory the verdict is judged on the plan (see :mod:`pipeline.flyability.verdict`).
    """
    planned_check = check(planned, limits, terrain, source="planned", min_duration_s=min_duration_s) if planned else None
    flown_check = (check(flown, limits, terrain, source="flown", min_duration_s=min_duration_s, tolerance=flown_tolerance)
                   if flown else None)
    verdict = decide(planned=planned_check, flown=flown_check, termination=termination)
    if tracking is None:
        tracking = tracking_from_trajectory(flown)
    report = build_report(
        verdict=verdict, limits=limits, planned=planned_check, flown=flown_check, scenario=scenario,
        tracking=tracking, termination=termination, seed=seed, planner=planner, speed_mps=speed_mps,
        extra={"flown_tolerance": flown_tolerance, "planning_limits": _planning_limits(scenario)},
    )
    images = None
    if figures:
        from pipeline.plots.report import report_figures

        cross = None
        if flown is not None:
            series = {k: getattr(flown, k) for k in ("cross_track_m", "lateral_cross_track_m", "vertical_cross_track_m")
                      if getattr(flown, k) is not None}
            cross = (flown.t_s, series) if series else None
        images = report_figures(
            terrain, planned=planned_check, flown=flown_check, cross_track=cross,
            start_m=getattr(scenario, "start_m", None), goal_m=getattr(scenario, "goal_m", None),
            ceiling_m=getattr(scenario, "ceiling_m", None),
        )
    return CheckedReport(report, render_html(report, images), planned_check, flown_check, verdict)


def write_check_report(out_dir: str | Path, **kwargs) -> dict:
    """:func:`make_check_report` (same keyword arguments), written into ``out_dir``; returns the report."""
    made = make_check_report(**kwargs)
    made.write(out_dir)
    return made.report


def planned_from(plan, speed_mps: float) -> Trajectory:
    """The planned trajectory at ``speed_mps`` of a plan in any of its forms.

    ``plan`` is a :class:`pipeline.planning.PlanOutcome` (its ``result.best_path``), a
    :class:`planners.path.Path` (exact derivatives ``d1_m``, ``d2_m``), or anything with
    ``waypoints_m`` and ``samples_m`` (``pipeline.planning.PlannedPath``, a read ``path.json``).
    """
    from pipeline.flyability.trajectory import planned_trajectory, trajectory_from_path

    result = getattr(plan, "result", None)
    path = getattr(result, "best_path", None) if result is not None else plan
    if path is None:
        raise ValueError("the plan has no path")
    if getattr(path, "d1_m", None) is not None and getattr(path, "d2_m", None) is not None:
        return trajectory_from_path(path.samples_m, speed_mps, d1_m=path.d1_m, d2_m=path.d2_m)
    if isinstance(path, Mapping):
        return planned_trajectory(path.get("waypoints_m"), path["samples_m"], speed_mps)
    return planned_trajectory(getattr(path, "waypoints_m", None), path.samples_m, speed_mps)


def planner_summary(plan) -> dict:
    """``name``, ``seed``, ``evaluations``, ``budget`` and the ``fitness`` terms of a plan, where known."""
    result = getattr(plan, "result", None)
    if result is not None:  # PlanOutcome
        terms = getattr(result, "best_terms", None) or {}
        return {
            "name": plan.planner, "seed": plan.seed, "evaluations": int(result.evaluations),
            "budget": "paper" if plan.budget is None else plan.budget,
            "fitness": {k: float(terms[k]) for k in ("total", "length", "curvature", "climb", "collision") if k in terms},
        }
    get = plan.get if isinstance(plan, Mapping) else (lambda key, default=None: getattr(plan, key, default))
    out = {"name": get("planner"), "seed": get("seed"), "evaluations": get("evaluations"), "fitness": get("fitness")}
    return {k: v for k, v in out.items() if v is not None}


def write_plan_report(out_dir: str | Path, scenario, plan, *, limits: Limits | None = None,
                      speed_mps: float | None = None, figures: bool = True) -> dict:
    """``flightworthy plan --report``: check the planned path (at cruise speed) and write the report.

    ``plan`` as in :func:`planned_from`. Without a flight, the verdict is judged on the plan,
    against :func:`judging_limits` (the airframe's).
    """
    limits = limits or judging_limits(scenario)
    speed_mps = speed_mps or cruise_speed_mps(scenario)
    info = planner_summary(plan)
    return write_check_report(
        out_dir, terrain=scenario.terrain, limits=limits, planned=planned_from(plan, speed_mps), scenario=scenario,
        seed=info.get("seed"), planner=info, speed_mps=speed_mps, figures=figures,
    )


def write_flight_report(out_dir: str | Path, scenario, plan, flight, *, limits: Limits | None = None,
                        speed_mps: float | None = None, seed: int | None = None, figures: bool = True) -> dict:
    """``flightworthy fly --report``: check the plan and the flight, write the report; returns it.

    ``flight`` is a :class:`pipeline.flying.FlightOutcome` (its log, tracking summary, seed and
    aircraft: when the flight used another airframe than the scenario's, the limits and the
    cruise speed are that airframe's) or a bare :class:`flight.log.FlightLog`. ``plan`` as in
    :func:`planned_from`, or None to check the flight alone.
    """
    from flight.log import tracking_summary
    from pipeline.flyability.trajectory import trajectory_from_flight_log

    log = getattr(flight, "log", flight)
    aircraft = getattr(flight, "aircraft", None)
    if aircraft and aircraft != scenario.aircraft.name:
        scenario = scenario.replace(aircraft=dataclasses.replace(scenario.aircraft, name=aircraft))
    limits = limits or judging_limits(scenario)  # the flown airframe's limits
    speed_mps = speed_mps or cruise_speed_mps(scenario)
    info = planner_summary(plan) if plan is not None else {}
    if seed is None:
        seed = getattr(flight, "seed", None)
    tracking = dict(getattr(flight, "tracking", None) or tracking_summary(log))
    termination = getattr(log.termination, "value", log.termination)
    return write_check_report(
        out_dir, terrain=scenario.terrain, limits=limits,
        planned=planned_from(plan, speed_mps) if plan is not None else None,
        flown=trajectory_from_flight_log(log) if len(log.columns["t_s"]) else None,
        scenario=scenario, termination=termination,
        tracking=tracking, seed=seed if seed is not None else info.get("seed"),
        planner=info, speed_mps=speed_mps, figures=figures,
    )


def judging_limits(scenario) -> Limits:
    """The limits a report judges flyability by: always the airframe's.

    In aircraft mode these are the scenario's limits (overrides included), the same object the
    planner used. In paper mode the planner's limits are the paper's (kappa_max = 0.5 per scenario
    unit, theta_max = pi/3, no clearance), which say nothing about an aircraft; the report then
    judges by the scenario airframe's envelope (the paper-mode overrides are in the planner's
    units and are not applied) and records the planner's limits beside them.
    """
    from pipeline.flyability.limits import resolve_limits, scenario_limits

    if scenario.limits.mode == "aircraft":
        return scenario_limits(scenario)
    from aircraft.airframe import load_airframe

    try:
        envelope = load_airframe(scenario.aircraft.name).envelope
    except ValueError as error:
        raise ConfigError(f"[aircraft] name: {error}", file=scenario.source, key="aircraft.name") from None
    return resolve_limits(dataclasses.replace(scenario.limits, mode="aircraft", max_curvature_per_m=None,
                                              max_climb_rad=None, max_descent_rad=None, min_clearance_m=None),
                          envelope, file=scenario.source)


def _planning_limits(scenario) -> dict | None:
    """The limits the planner used (the scenario's), for the record beside the judging limits."""
    if scenario is None or not hasattr(scenario, "limits"):
        return None
    from pipeline.flyability.limits import scenario_limits

    try:
        return limits_record(scenario_limits(scenario))
    except ConfigError:
        return None


def cruise_speed_mps(scenario) -> float:
    """The scenario airframe's cruise speed: the speed planned paths are time-parameterized at."""
    from aircraft.airframe import load_airframe

    try:
        return float(load_airframe(scenario.aircraft.name).envelope.cruise_speed_mps)
    except ValueError as error:  # unknown or malformed airframe
        raise ConfigError(f"[aircraft] name: {error}", file=scenario.source, key="aircraft.name") from None


def is_flyable(report: Mapping) -> bool:
    return report.get("verdict") == FLYABLE


def exit_code(report: Mapping) -> int:
    """CLI exit code of a verdict: 0 FLYABLE, 1 NOT_FLYABLE, 3 ERROR (pipeline.cli.main's convention)."""
    return {FLYABLE: 0, ERROR: 3}.get(report.get("verdict"), 1)
