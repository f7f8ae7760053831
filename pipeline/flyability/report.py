"""The content of one job's flyability report: the ``report.json`` dict (schema: docs/report-schema.md).

* :class:`Report` holds the checks, the verdict and what the job knows (scenario, planner terms,
  tracking, termination, seed) and renders itself as the JSON-ready dict (:meth:`Report.to_dict`);
* :func:`error_report` is the report of a job that failed (verdict ``ERROR``, message, traceback);
* :func:`judging_limits` and :func:`cruise_speed_mps`: what a report judges by.

Units in ``report.json`` are SI and radians (``unit`` says which per violation); the HTML page
(:mod:`pipeline.flyability.html`) shows angles in degrees. Writing, checking and drawing in one
call: :mod:`pipeline.reporting`.
"""

from __future__ import annotations

import math
import traceback as traceback_module
import types
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aircraft.airframe import load_airframe
from flightworthy.protocols import Terrain
from pipeline.config.scenario import Scenario
from pipeline.errors import ConfigError
from pipeline.flyability.checker import CheckResult
from pipeline.flyability.kinds import metres
from pipeline.flyability.limits import Limits, scenario_limits
from pipeline.flyability.trajectory import Trajectory, planned_trajectory, trajectory_from_path
from pipeline.flyability.verdict import Verdict, decide, exit_code_for_verdicts
from pipeline.io import json_safe, provenance

SCHEMA_VERSION = 1


# ----------------------------------------------------------------------------------------------
# JSON


def tracking_from_trajectory(flown: Trajectory | None) -> dict:
    """Cross-track RMS / max from a trajectory's ``cross_track_m`` (used when no summary is given)."""
    if flown is None or flown.cross_track_m is None:
        return {}
    e = flown.cross_track_m
    return {"cross_track_rms_m": float(np.sqrt(np.mean(e**2))), "cross_track_max_m": float(np.max(np.abs(e)))}


@dataclass(frozen=True)
class Report:
    """One flyability report: the verdict, the checks it was reached on and what the job knows.

    ``planner`` holds what ``path.json`` says about the plan (``name``, ``fitness`` terms,
    ``evaluations``, ``seed``); ``tracking`` is the flight's tracking summary; ``speed_mps`` the
    speed the planned path was time-parameterized at; ``error`` {``message``, ``traceback``,
    ``stage``} for ERROR reports; ``extra`` adds top-level entries (a batch job's ``refinement``
    record, ``flown_tolerance``, ...). :meth:`to_dict` renders it as ``report.json``
    (docs/report-schema.md, :data:`SCHEMA_VERSION`).
    """

    verdict: Verdict
    limits: Limits | None = None
    planned: CheckResult | None = None
    flown: CheckResult | None = None
    scenario: Scenario | None = None
    tracking: Mapping[str, Any] = field(default_factory=dict)
    termination: str | None = None
    seed: int | None = None
    planner: Mapping[str, Any] = field(default_factory=dict)
    speed_mps: float | None = None
    error: Mapping[str, Any] | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("tracking", "planner", "extra"):
            object.__setattr__(self, name, types.MappingProxyType(dict(getattr(self, name) or {})))
        if self.error is not None:
            object.__setattr__(self, "error", types.MappingProxyType(dict(self.error)))

    def checks(self) -> dict[str, CheckResult | None]:
        return {"planned": self.planned, "flown": self.flown}

    def to_dict(self) -> dict:
        """The ``report.json`` dict (docs/report-schema.md), JSON-safe; ``provenance`` says when it was rendered."""
        checks = self.checks()
        report = {
            "schema_version": SCHEMA_VERSION,
            "verdict": self.verdict.verdict,
            "reasons": list(self.verdict.reasons),
            "basis": self.verdict.basis,
            "diagnosis": self.verdict.diagnosis,
            "scenario": getattr(self.scenario, "name", None),
            "seed": self.seed,
            "termination": self.termination,
            "limits": self.limits.to_dict() if self.limits is not None else None,
            "violations": {
                source: [v.to_dict() for v in c.violations] if c is not None else []
                for source, c in checks.items()
            },
            "checks": {source: c.summary() if c is not None else None for source, c in checks.items()},
            "min_duration_s": next((c.min_duration_s for c in checks.values() if c is not None), None),
            "planned_speed_mps": self.speed_mps,
            "tracking": dict(self.tracking),
            "planner": dict(self.planner),
            "provenance": provenance(self.scenario),
        }
        if self.error is not None:
            report["error"] = dict(self.error)
        if self.extra:
            report.update(self.extra)
        return json_safe(report)


def error_report(
    error: BaseException | str,
    *,
    scenario: Scenario | None = None,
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
    return Report(verdict=verdict, scenario=scenario, seed=seed, limits=limits,
                  error={"stage": stage, "message": message, "traceback": traceback_text}).to_dict()


def planned_from(plan, speed_mps: float, wind_mps=None) -> Trajectory:
    """The planned trajectory at ``speed_mps`` (the airspeed, through ``wind_mps`` when given) of a plan
    in any of its forms.

    ``plan`` is a :class:`pipeline.planning.PlanOutcome` (its ``result.best_path``), a
    :class:`planners.path.Path` (exact derivatives ``d1_m``, ``d2_m``), or anything with
    ``waypoints_m`` and ``samples_m`` (``pipeline.planning.PlannedPath``, a read ``path.json``).
    """
    result = getattr(plan, "result", None)
    path = getattr(result, "best_path", None) if result is not None else plan
    path = getattr(plan, "path_to_fly", None) or path  # a refined PlanOutcome: the path it flies
    if path is None:
        raise ValueError("the plan has no path")
    if getattr(path, "d1_m", None) is not None and getattr(path, "d2_m", None) is not None:
        return trajectory_from_path(path.samples_m, speed_mps, d1_m=path.d1_m, d2_m=path.d2_m, wind_mps=wind_mps)
    if isinstance(path, Mapping):
        return planned_trajectory(path.get("waypoints_m"), path["samples_m"], speed_mps, wind_mps=wind_mps)
    return planned_trajectory(getattr(path, "waypoints_m", None), path.samples_m, speed_mps, wind_mps=wind_mps)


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


def planning_limits_record(scenario: Scenario) -> dict | None:
    """The limits the planner used (the scenario's), for the record beside the judging limits."""
    if scenario is None or not hasattr(scenario, "limits"):
        return None
    try:
        return scenario_limits(scenario).to_dict()
    except ConfigError:
        return None


def cruise_speed_mps(scenario: Scenario) -> float:
    """The scenario airframe's cruise speed: the speed planned paths are time-parameterized at."""
    try:
        return float(load_airframe(scenario.aircraft.name).envelope.cruise_speed_mps)
    except ValueError as error:  # unknown or malformed airframe
        raise ConfigError(f"[aircraft] name: {error}", file=scenario.source, key="aircraft.name") from None


def outside_map(position_m, terrain: Terrain) -> dict | None:
    """How far a trajectory leaves the map: ``{"samples", "of", "max_distance_m"}``, None if it stays on it.

    Outside the map the terrain is not part of the scenario (a DEM has no data there), so a path
    that loops outside it is judged over ground nobody described: the report says so.
    """
    xy = np.asarray(position_m, dtype=float)[:, :2]
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    dx = np.maximum(np.maximum(x0 - xy[:, 0], xy[:, 0] - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - xy[:, 1], xy[:, 1] - y1), 0.0)
    distance_m = np.hypot(dx, dy)
    outside = distance_m > 0.0
    if not outside.any():
        return None
    return {"samples": int(outside.sum()), "of": int(len(xy)), "max_distance_m": float(distance_m.max())}


def outside_map_record(terrain: Terrain, *, planned: CheckResult | None = None, flown: CheckResult | None = None) -> dict:
    """``report.json``'s ``outside_map``: :func:`outside_map` of the planned path and of the flight."""
    return {source: outside_map(c.position_m, terrain) if c is not None else None
            for source, c in (("planned", planned), ("flown", flown))}


def outside_map_text(source: str, record: Mapping) -> str:
    """"the planned path leaves the map: 23 of 100 samples outside, up to 41 m beyond its edge"."""
    what = "planned path" if source == "planned" else "flight"
    return (f"the {what} leaves the map: {record['samples']} of {record['of']} samples outside, "
            f"up to {metres(record['max_distance_m'])} m beyond its edge (terrain there is not part of the scenario)")


def map_warnings(report: Mapping) -> list[str]:
    """The ``outside_map`` entries of a report as sentences (:func:`outside_map_text`), planned first, then
    what the terrain's file lacked (:func:`terrain_warnings` of the report's settings)."""
    record = report.get("outside_map") or {}
    settings = (report.get("provenance") or {}).get("settings") or {}
    return ([outside_map_text(source, record[source]) for source in ("planned", "flown") if record.get(source)]
            + terrain_warnings(settings.get("terrain") or {}))


def terrain_warnings(terrain: Mapping) -> list[str]:
    """What a DEM's file did not give as it is, one sentence each: heights filled in where the file had
    none (how many, the share of the map and where) and heights converted from feet (the scenario's
    ``to_dict()["terrain"]``, or a report's ``provenance.settings.terrain``)."""
    out = []
    nodata = terrain.get("nodata")
    if nodata:
        x0, y0, x1, y1 = nodata["box_m"]
        reprojected = bool((terrain.get("geo") or {}).get("source_crs"))
        why = " (NODATA, or outside its footprint on the reprojected grid)" if reprojected else ""
        out.append(f"{nodata['count']} terrain nodes ({100.0 * nodata['fraction']:.2g} % of the map) had no height in "
                   f"'{terrain.get('file')}'{why} and were filled with the nearest valid height: within x {x0:.0f}-{x1:.0f} m, "
                   f"y {y0:.0f}-{y1:.0f} m (that terrain is invented)")
    unit = terrain.get("height_unit")
    if unit:
        plural = {"foot": "feet", "US survey foot": "US survey feet"}.get(unit, unit)
        out.append(f"the heights of '{terrain.get('file')}' are in {plural}, converted to metres")
    return out


def wind_of(tracking: Mapping | None, scenario: Scenario) -> tuple[float, float, str] | None:
    """The wind a flight had, ``(speed_mps, from_rad, turbulence)``: the tracking summary's (what was
    flown, with command-line overrides), else the scenario's; None when neither says."""
    tracking = tracking or {}
    if "wind_speed_mps" in tracking and "wind_from_deg" in tracking:
        return (float(tracking["wind_speed_mps"]), math.radians(float(tracking["wind_from_deg"])),
                str(tracking.get("turbulence", "none")))
    wind = getattr(scenario, "wind", None)
    return None if wind is None else (float(wind.speed_mps), float(wind.from_rad), str(wind.turbulence))


def exit_code(report: Mapping) -> int:
    """CLI exit code of a report's verdict: 0 FLYABLE, 1 NOT_FLYABLE, 3 ERROR (:mod:`pipeline.errors`)."""
    return exit_code_for_verdicts([report.get("verdict")])
