"""The energy window of the flown climb check: which window tells a sustained climb from turbulence.

The flown check reads climb and descent through the air as the rate of energy height ``E = h + V_a^2 / 2g``
averaged over a window of :data:`pipeline.flyability.limits.ENERGY_WINDOW_TIME_CONSTANTS` airspeed time
constants (docs/flyability.md, "The flight in the air mass"). Too short a window reads a few seconds of
turbulence (the drag of its gusts, the controller's answer to them) as a climb or descent beyond the
aircraft's; too long a window averages an excess away into the flight around it. Measured here per airframe (``aerosonde``,
``c172p``), on straight eastbound paths over flat ground at height 0 flown with
``pipeline.flying.fly_scenario`` (JSBSim, the NMPC at 5 Hz, JSBSim's Milspec turbulence):

* honest paths (specificity): a straight climb (``climb``) and a straight descent (``descent``) at the
  planning limit of the scenario's turbulence (``judging_limits`` times its planning margin, the turbulence
  reserve included: what a planner may ask), at the worst altitude the path spans, in calm air (one flight:
  the seed changes nothing), light and moderate turbulence (seeds :data:`SEEDS`). Specificity is the share
  of flights whose flown check has no sustained ``climb`` or ``descent`` violation;
* too-steep paths (sensitivity): straight climbs (``steep_climb``) and descents (``steep_descent``) at
  :data:`STEEP_FACTORS` times the airframe's own sustained climb (steepest steady descent) at the path's lowest
  point (``aircraft_limits``: the envelope sweep, no planning factors), which the aircraft cannot hold, in the
  same air. Sensitivity is the share of flights flagged with a sustained ``climb`` (``descent``) violation;
  the tables also give the share judged NOT FLYABLE for any reason (the airspeed and corridor checks do not
  depend on the window). A climb's energy rate cannot exceed what the engine supplies, so a too-steep climb
  shows as the aircraft falling below the plan (the corridor), not as an energy climb beyond the limit; a
  descent's can (the aircraft dives and gains drag).

The paths' lowest point is :data:`ABOVE_CLEARANCE_M` above the airframe's clearance. Each is a level lead-in of
15 s, a 4 s blend into its flight-path angle, then :data:`CLIMB_S` s at it. Every flight is checked as a report
checks it (``pipeline.reporting.flight_request`` and ``make_check_report``: the airframe's own limits, the 2 %
flown tolerance, the 1 s sustained rule) with energy windows of :data:`WINDOWS_TC` airspeed time constants,
re-checking the same log per window (the flight is flown once). Prints per airframe, path and turbulence the
flights flagged per window and the largest energy climb (descent) over its limit, then both airframes pooled.
Writes ``bench/results/energy_window.json`` (every flight and window). 492 flights, about 2 CPU minutes
(2.7 minutes wall on the shared 2-core machine, 2026-12-24).

    python -m bench.bench_energy_window [--seeds N] [--airframe NAME]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from aircraft.airframe import load_airframe
from bench.bench_tracking_margins import MAP_MARGIN_M, flat_scenario
from pipeline.flyability.limits import ENERGY_WINDOW_TIME_CONSTANTS, aircraft_limits, judging_limits
from pipeline.flying import fly_scenario
from pipeline.io import write_json_atomic
from pipeline.reporting import flight_request, make_check_report

RESULTS = Path(__file__).resolve().parent / "results" / "energy_window.json"
AIRFRAMES = ("aerosonde", "c172p")
WINDOWS_TC = (1.0, 2.0, 3.0, 4.0, 6.0, 8.0)  # energy windows, in airspeed time constants
TURBULENCE = ("none", "light", "moderate")
STEEP_FACTORS = (1.3, 1.6)  # of the airframe's own sustained climb (steepest steady descent)
SEEDS = tuple(range(1, 21))
ABOVE_CLEARANCE_M = 100.0  # the paths' lowest point above the airframe's clearance (no clearance verdicts)
LEAD_IN_S = 15.0  # level, at the airframe's clearance (the start in the air mass settles within it)
BLEND_S = 4.0  # the flight-path angle blends in over this long
CLIMB_S = 60.0  # then holds it this long
SAMPLES = 400
CLIMB_KINDS = ("climb", "descent")


def straight_path(speed_mps: float, gamma_rad: float, start_z_m: float) -> np.ndarray:
    """Eastbound: level for :data:`LEAD_IN_S`, a cosine blend into ``gamma_rad`` over :data:`BLEND_S`, then
    ``gamma_rad`` for :data:`CLIMB_S` (lengths at ``speed_mps``), from ``(margin, margin, start_z_m)``."""
    lead_m, blend_m, hold_m = LEAD_IN_S * speed_mps, BLEND_S * speed_mps, CLIMB_S * speed_mps
    s = np.linspace(0.0, lead_m + blend_m + hold_m, SAMPLES)
    share = np.clip((s - lead_m) / blend_m, 0.0, 1.0)
    slope = np.tan(gamma_rad) * 0.5 * (1.0 - np.cos(np.pi * share))
    z = start_z_m + np.concatenate([[0.0], np.cumsum(0.5 * (slope[1:] + slope[:-1]) * np.diff(s))])
    x = MAP_MARGIN_M + np.concatenate([[0.0], np.cumsum(np.diff(s) / np.sqrt(1.0 + slope[1:] ** 2))])
    return np.column_stack([x, np.full_like(s, MAP_MARGIN_M), z])


def case_path(airframe_name: str, case: str, turbulence: str, factor: float) -> tuple[np.ndarray, float]:
    """The path of ``case`` and its flight-path angle (rad): ``climb``, ``descent`` at the planning limit of
    ``turbulence`` at the worst altitude the path spans; ``steep_climb``, ``steep_descent`` at ``factor`` times
    the airframe's own sustained climb (steepest steady descent) at the path's lowest altitude."""
    airframe = load_airframe(airframe_name)
    speed, floor_m = airframe.envelope.cruise_speed_mps, airframe.envelope.min_clearance_m + ABOVE_CLEARANCE_M
    key = "max_climb_rad" if case.endswith("climb") else "max_descent_rad"
    sign = 1.0 if case.endswith("climb") else -1.0
    heights = np.array([floor_m])
    for _ in range(3):  # the limits of the altitudes the path spans, then the path of those limits
        probe = flat_scenario(airframe_name, np.array([[0.0, 0.0, floor_m], [1000.0, 0.0, heights.max()]]),
                              wind_mps=0.0, from_deg=0.0, turbulence=turbulence)
        planning = judging_limits(probe)
        if case.startswith("steep"):
            own = aircraft_limits(probe, planning).at_altitudes(key, np.array([floor_m]))
            gamma = sign * factor * float(own[0])
        else:
            gamma = sign * planning.planning_margin * float(np.min(planning.at_altitudes(key, heights)))
        shape = straight_path(speed, gamma, 0.0)
        path = shape + np.array([0.0, 0.0, floor_m - shape[:, 2].min()])  # a descent starts at its top
        heights = np.linspace(path[:, 2].min(), path[:, 2].max(), 50)
    return path, gamma


def judge(request, window_s: float) -> dict:
    """The flown check of one flight with an energy window of ``window_s``: its climb violations and verdict."""
    made = make_check_report(dataclasses.replace(request, energy_window_s=window_s, figures=False))
    sustained = [v for v in made.flown.violations if v.sustained]
    climbs = [v for v in sustained if v.kind in CLIMB_KINDS]
    worst = max((abs(v.worst) - v.limit for v in climbs), default=None)
    series, limit = made.flown.series, made.flown.limit_series
    return {"window_s": window_s,
            "climb_over_limit_max": float(np.max(series["climb"] / limit["climb"])),
            "descent_over_limit_max": float(np.max(series["descent"] / limit["descent"])), "climb_flagged": bool(climbs),
            "climb_kinds": sorted({v.kind for v in climbs}), "climb_seconds": float(sum(v.duration_s for v in climbs)),
            "worst_excess_deg": None if worst is None else math.degrees(worst),
            "flyable": made.verdict.verdict == "FLYABLE", "reasons": list(made.verdict.reasons),
            "sustained_kinds": sorted({v.kind for v in sustained})}


def fly_case(airframe_name: str, case: str, turbulence: str, seed: int, factor: float = 1.0) -> dict:
    """One flight of a case, judged with every window of :data:`WINDOWS_TC`."""
    path, gamma = case_path(airframe_name, case, turbulence, factor)
    scenario = flat_scenario(airframe_name, path, wind_mps=0.0, from_deg=0.0, turbulence=turbulence)
    flight = fly_scenario(scenario, path, seed=seed)
    request = flight_request(scenario, {"waypoints_m": None, "samples_m": path}, flight, figures=False)
    tau_s = load_airframe(airframe_name).time_constants.airspeed_s
    c = flight.log.columns
    return {"airframe": airframe_name, "case": case, "factor": factor, "turbulence": turbulence, "seed": seed,
            "flight_path_deg": math.degrees(gamma), "termination": flight.log.termination.value,
            "duration_s": flight.log.duration_s, "airspeed_min_mps": float(np.min(c["airspeed_mps"])),
            "airspeed_time_constant_s": tau_s,
            "windows": [judge(request, k * tau_s) | {"time_constants": k} for k in WINDOWS_TC]}


def flights(airframes, seeds) -> list[tuple]:
    """Every flight's arguments: (airframe, case, turbulence, seed, factor)."""
    out = []
    for name in airframes:
        cases = [("climb", 1.0), ("descent", 1.0)] + [(c, f) for c in ("steep_climb", "steep_descent") for f in STEEP_FACTORS]
        for case, factor in cases:
            for level in TURBULENCE:
                out += [(name, case, level, s, factor) for s in (seeds if level != "none" else seeds[:1])]
    return out


def group_label(row: dict) -> str:
    return f"{row['case']} {row['factor']:.1f}x" if row["case"].startswith("steep") else f"{row['case']} (plan)"


def table(rows: list[dict]) -> list[dict]:
    """Per airframe, case and turbulence: the share flagged for a sustained climb or descent, per window."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault((row["airframe"], group_label(row), row["turbulence"]), []).append(row)
    out = []
    for (airframe, label, level), members in groups.items():
        flagged = [sum(r["windows"][i]["climb_flagged"] for r in members) for i in range(len(WINDOWS_TC))]
        not_flyable = [sum(not r["windows"][i]["flyable"] for r in members) for i in range(len(WINDOWS_TC))]
        key = "descent_over_limit_max" if "descent" in label else "climb_over_limit_max"
        ratio = [max(r["windows"][i][key] for r in members) for i in range(len(WINDOWS_TC))]
        out.append({"airframe": airframe, "case": label, "turbulence": level, "flights": len(members),
                    "climb_flagged": flagged, "not_flyable": not_flyable, "over_limit_max": ratio,
                    "flight_path_deg": members[0]["flight_path_deg"],
                    "airspeed_min_mps": min(r["airspeed_min_mps"] for r in members)})
    return out


def totals(rows: list[dict]) -> list[dict]:
    """Per window, pooled over both airframes in light and moderate turbulence: specificity (honest paths
    judged free of sustained climb and descent violations), the descent check's sensitivity to too-steep
    descents, the climb check's to too-steep climbs, and the share of too-steep climbs judged NOT FLYABLE."""
    rough = [r for r in rows if r["turbulence"] != "none"]
    honest = [r for r in rough if not r["case"].startswith("steep")]
    steep_descent = [r for r in rough if r["case"] == "steep_descent"]
    steep_climb = [r for r in rough if r["case"] == "steep_climb"]
    out = []
    for i, k in enumerate(WINDOWS_TC):
        out.append({"time_constants": k,
                    "specificity": (sum(not r["windows"][i]["climb_flagged"] for r in honest), len(honest)),
                    "steep_descent_flagged": (sum(r["windows"][i]["climb_flagged"] for r in steep_descent), len(steep_descent)),
                    "steep_climb_flagged": (sum(r["windows"][i]["climb_flagged"] for r in steep_climb), len(steep_climb)),
                    "steep_climb_not_flyable": (sum(not r["windows"][i]["flyable"] for r in steep_climb), len(steep_climb))})
    return out


def print_totals(pooled: list[dict]) -> None:
    print("both airframes, light and moderate turbulence pooled")
    print(f"{'window':>6s} | {'specificity':>14s} | {'steep descents flagged':>22s} | {'steep climbs: climb flagged':>27s} | "
          f"{'not FLYABLE':>11s}")

    def cell(pair: tuple[int, int], width: int) -> str:
        return f"{pair[0]:d}/{pair[1]:d} ({100.0 * pair[0] / max(pair[1], 1):.0f} %)".rjust(width)

    for t in pooled:
        print(f"{t['time_constants']:4g}tc | {cell(t['specificity'], 14)} | {cell(t['steep_descent_flagged'], 22)} | "
              f"{cell(t['steep_climb_flagged'], 27)} | {cell(t['steep_climb_not_flyable'], 11)}")


def print_table(summary: list[dict]) -> None:
    head = " ".join(f"{k:>5g}tc" for k in WINDOWS_TC)
    print("flights flagged with a sustained climb/descent violation (of n), per energy window in airspeed time "
          "constants; [not FLYABLE for any reason]")
    print(f"{'airframe':9s} {'case':18s} {'turb':8s} {'gamma':>6s} {'Vmin':>5s} {'n':>2s} | {head}")
    for g in summary:
        cells = " ".join(f"{f:>3d}[{n:d}]" for f, n in zip(g["climb_flagged"], g["not_flyable"]))
        print(f"{g['airframe']:9s} {g['case']:18s} {g['turbulence']:8s} {g['flight_path_deg']:6.2f} "
              f"{g['airspeed_min_mps']:5.1f} {g['flights']:2d} | {cells}")
    print("the largest energy climb (descent cases: descent) over its limit, of all the group's flights "
          "(flagged above 1.02 for 1 s or longer)")
    print(f"{'airframe':9s} {'case':18s} {'turb':8s} | {head}")
    for g in summary:
        print(f"{g['airframe']:9s} {g['case']:18s} {g['turbulence']:8s} | " + " ".join(f"{v:7.2f}" for v in g["over_limit_max"]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=len(SEEDS), help="turbulence seeds per case (default 20)")
    parser.add_argument("--airframe", choices=AIRFRAMES, help="one airframe only")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error("--seeds must be at least 1")
    airframes = (args.airframe,) if args.airframe else AIRFRAMES
    start_cpu, start_wall = time.process_time(), time.perf_counter()
    rows = []
    for name, case, level, seed, factor in flights(airframes, tuple(range(1, args.seeds + 1))):
        rows.append(fly_case(name, case, level, seed, factor))
        print(f"  {name} {case} {factor:.1f} {level} seed {seed}: {rows[-1]['termination']} "
              f"{rows[-1]['duration_s']:.0f} s", file=sys.stderr, flush=True)
    summary, pooled = table(rows), totals(rows)
    print_table(summary)
    print_totals(pooled)
    cpu_s, wall_s = time.process_time() - start_cpu, time.perf_counter() - start_wall
    print(f"{len(rows)} flights, {cpu_s:.0f} s CPU, {wall_s:.0f} s wall; the project's window: "
          f"{ENERGY_WINDOW_TIME_CONSTANTS:g} time constants")
    write_json_atomic(RESULTS, {"date": time.strftime("%Y-%m-%d"), "machine": platform.platform(),
                                "windows_time_constants": list(WINDOWS_TC), "summary": summary, "pooled": pooled, "flights": rows,
                                "cpu_s": cpu_s, "wall_s": wall_s})
    print(RESULTS)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
