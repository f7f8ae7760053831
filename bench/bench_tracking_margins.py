"""Tracking error on paths at the planned limits: the measurements behind the airframes' ``[tracking]`` margins.

For each airframe (``c172p``, ``aerosonde``) and each turbulence level
(``pipeline.registry.turbulence_levels()``), four paths that ride the limits the planner plans to
(the airframe's envelope by altitude times the planning margin, ``pipeline.flyability.limits``),
every turn at the planned minimum radius (3-D curvature at the planned limit):

* ``s_climb``: an S-curve (two 90 deg turns, clothoid entries) climbing at the planned climb limit,
  from the airframe's clearance above the ground (``flight.paths.s_curve_climb``);
* ``s_descent``: the same S-curve descending at the planned descent limit down to the clearance;
* ``helix_climb``: 1.5 turns climbing at the planned climb limit from the clearance (``flight.paths.helix``);
* ``helix_descent``: 1.5 turns descending at the planned descent limit down to the clearance.

The radius, climb and descent are the planned limits at the worst altitude the path reaches. Each
path starts eastbound with a straight level lead-in of :data:`START_S` + 5 s. Three cases:

* ``calm``: no steady wind;
* ``wind``: a steady wind (:data:`WIND_MPS`: 12 m/s for the c172p, 10 m/s for the aerosonde) from
  eight directions (every 45 deg; 90 is a headwind at the start, 270 a tailwind) on the same paths,
  as the planner plans today (it does not know the wind);
* ``wind_limits``: the same winds on paths at the limits the wind leaves over the ground
  (:func:`in_wind`: radius x ((V + W) / V)^2, climb and descent as flown through the air in a tailwind).

Every flight is ``pipeline.flying.fly_scenario`` over flat ground at height 0 (AGL = altitude, so
JSBSim's MIL-F-8785C turbulence has the intensity and scales of flight at the clearance floor)
with a scenario's defaults: the default controller (``nmpc``) at 5 Hz (the rate of most built-in
scenarios), JSBSim at the airframe's rate, the automatic goal radius and time limit. Turbulence
seeds 1..N (``--seeds``, default 5); without turbulence each flight is flown once (the seed
changes nothing there).

Measured per flight from the log's ``vertical_cross_track_m`` and ``lateral_cross_track_m`` (20 Hz
rows): the maximum and 99th percentile of the absolute error after the first :data:`START_S`
seconds, and the maximum within them (``start``). The start is measured apart: until every flight
started in the air mass (docs/flight.md, "The start in the air mass") the aircraft was trimmed in
still air and the wind switched on after the trim, so a crosswind threw it 11-24 m sideways in the
first seconds and a 10 m/s tailwind stalled the aerosonde at once; now the window holds little but
the turbulence's own error. A flight that ends inside the start window is listed and left out; one
that ends later counts with the errors it had.

Printed: one row per airframe, turbulence level and case (all paths, directions and seeds pooled:
the largest maximum and its flight, the p99 of all rows, the start window's maximum, the lowest
height above the ground); the largest errors per path; and the margins for the airframe files: the
maximum over ``calm`` and ``wind_limits`` (:data:`MARGIN_CASES`) rounded up to :data:`ROUND_TO_M`,
beside the airframe file's ``[tracking]`` values and the maximum of ``wind``. Writes
``bench/results/tracking_margins.json`` (every flight, every row, the margins). 2176 flights, 6-11 CPU
minutes: 14 minutes wall on 2 cores at load average 4-5, 31 at 6-11 (2026-12-24); ``--quick`` (2 seeds,
wind from 0, 90 and 225 deg, 392 flights) 2 minutes.

    python -m bench.bench_tracking_margins [--quick] [--seeds N] [--airframe NAME]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from aircraft.airframe import AirframeFileError, load_airframe
from bench.machine import load_average
from flight.paths import helix, s_curve_climb
from pipeline.config.scenario import LimitsConfig, parse_scenario
from pipeline.flyability.limits import DEFAULT_PLANNING_MARGIN, resolve_limits
from pipeline.flying import fly_scenario
from pipeline.registry import turbulence_levels

RESULTS = Path(__file__).resolve().parent / "results" / "tracking_margins.json"
AIRFRAMES = ("c172p", "aerosonde")
WIND_MPS = {"c172p": 12.0, "aerosonde": 10.0}  # the steady wind of the windy flights, per airframe
WIND_FROM_DEG = tuple(45.0 * k for k in range(8))  # the paths start eastbound: 90 head, 270 tail, 0 and 180 cross
QUICK_WIND_FROM_DEG = (0.0, 90.0, 225.0)
PATHS = ("s_climb", "s_descent", "helix_climb", "helix_descent")
RATE_HZ = 5.0  # the controller rate of most built-in scenarios
START_S = 10.0  # the start window, measured apart from the rest of the flight
ROUND_TO_M = 0.5  # the airframe files' margins: the measured maximum rounded up to this
MAP_MARGIN_M = 1500.0  # flat ground around the path
HELIX_TURNS = 1.5  # every course through the wind at least once


def planned_limits(airframe, altitudes_m) -> tuple[float, float, float]:
    """The planned minimum radius (m), climb and descent (rad) over ``altitudes_m``: the worst of each.

    The planner's limits (``resolve_limits`` in aircraft mode, the airframe's envelope by altitude)
    times the default planning margin, as the planner and the refinement plan to them.
    """
    limits = resolve_limits(LimitsConfig(mode="aircraft"), airframe.envelope, table=airframe.envelope_table)
    m = DEFAULT_PLANNING_MARGIN
    heights = np.asarray(altitudes_m, dtype=float)
    curvature = m * float(np.min(limits.at_altitudes("max_curvature_per_m", heights)))
    climb = m * float(np.min(limits.at_altitudes("max_climb_rad", heights)))
    descent = m * float(np.min(limits.at_altitudes("max_descent_rad", heights)))
    return 1.0 / curvature, climb, descent


def in_wind(radius_m: float, climb_rad: float, descent_rad: float, airspeed_mps: float, wind_mps: float):
    """The limits over the ground that a wind of ``wind_mps`` from any direction leaves.

    Downwind the ground speed is ``V + W``: the same bank turns on a radius ``((V + W) / V)**2``
    times larger, and the same climb (descent) angle through the air makes
    ``atan(V sin(gamma) / (V cos(gamma) + W))`` over the ground.
    """
    v, w = airspeed_mps, wind_mps

    def over_ground(gamma: float) -> float:
        return math.atan2(v * math.sin(gamma), v * math.cos(gamma) + w)

    return radius_m * ((v + w) / v) ** 2, over_ground(climb_rad), over_ground(descent_rad)


def _build(kind: str, radius_m: float, gamma_rad: float, speed_mps: float, start_z_m: float) -> np.ndarray:
    """A path of ``kind`` whose 3-D curvature is ``1 / radius_m`` where it turns at constant climb ``gamma_rad``.

    The straight lead-in lasts :data:`START_S` + 5 s at the airspeed, so the start window flies it alone even
    with a tailwind of 40 % of the airspeed.
    """
    r = radius_m * math.cos(gamma_rad)  # flight.paths radii are per arc length: 3-D curvature cos(gamma) / r
    lead_in_m, ramp_m = (START_S + 5.0) * speed_mps, 4.0 * speed_mps
    if kind.startswith("s_"):
        return s_curve_climb(r, turn_rad=np.pi / 2, climb_rad=gamma_rad, lead_in_m=lead_in_m, ramp_m=ramp_m,
                             start_m=(0.0, 0.0, start_z_m))
    return helix(r, flight_path_rad=gamma_rad, turns=HELIX_TURNS, lead_in_m=lead_in_m, ramp_m=ramp_m,
                 start_m=(0.0, 0.0, start_z_m))


def limit_path(airframe, kind: str, wind_mps: float = 0.0) -> tuple[np.ndarray, dict]:
    """The path ``kind`` (:data:`PATHS`) at the planned limits, its lowest point at the airframe's clearance.

    ``wind_mps`` > 0: at the limits that wind leaves over the ground (:func:`in_wind`).
    """
    floor_m = airframe.envelope.min_clearance_m
    speed_mps = airframe.envelope.cruise_speed_mps
    climbing = kind.endswith("climb")
    heights = np.array([floor_m])
    for _ in range(3):  # the limits of the altitudes the path spans, then the path of those limits
        radius_m, climb_rad, descent_rad = in_wind(*planned_limits(airframe, heights), speed_mps, wind_mps)
        gamma = climb_rad if climbing else -descent_rad
        shape = _build(kind, radius_m, gamma, speed_mps, 0.0)
        path = shape + np.array([0.0, 0.0, floor_m - shape[:, 2].min()])
        heights = np.linspace(path[:, 2].min(), path[:, 2].max(), 50)
    info = {"radius_m": radius_m, "flight_path_deg": math.degrees(gamma), "length_m": float(np.sum(
        np.linalg.norm(np.diff(path, axis=0), axis=1))), "z_min_m": float(path[:, 2].min()), "z_max_m": float(path[:, 2].max())}
    return path, info


def flat_scenario(airframe_name: str, path: np.ndarray, *, wind_mps: float, from_deg: float, turbulence: str):
    """A validated scenario around ``path`` over flat ground at height 0, with a scenario's defaults."""
    lo, hi = path[:, :2].min(axis=0), path[:, :2].max(axis=0)
    size = (hi - lo) + 2.0 * MAP_MARGIN_M
    data = {
        "name": "tracking_margins",
        "terrain": {"kind": "gaussian", "size_m": [float(v) for v in size], "ceiling_m": float(path[:, 2].max() + 1000.0),
                    "peaks": [{"x_m": float(size[0] / 2), "y_m": float(size[1] / 2), "h_m": 0.0, "sx_m": 500.0, "sy_m": 500.0}]},
        "start": {"position_m": [float(v) for v in path[0]]}, "goal": {"position_m": [float(v) for v in path[-1]]},
        "limits": {"mode": "aircraft"}, "aircraft": {"name": airframe_name},
        "controller": {"name": "nmpc", "rate_hz": RATE_HZ},
        "wind": {"speed_mps": wind_mps, "from_deg": from_deg, "turbulence": turbulence},
    }
    return parse_scenario(data, file="bench_tracking_margins", base_dir=Path("."), source="bench_tracking_margins")


def _abs_stats(values: np.ndarray) -> tuple[float, float]:
    """Max and 99th percentile of ``|values|`` (0, 0 when empty)."""
    if not len(values):
        return 0.0, 0.0
    magnitude = np.abs(values)
    return float(magnitude.max()), float(np.percentile(magnitude, 99))


def fly_one(airframe_name: str, kind: str, path: np.ndarray, *, turbulence: str, wind_mps: float, from_deg: float,
            seed: int) -> tuple[dict, np.ndarray, np.ndarray]:
    """One flight: its summary row and the absolute vertical and lateral errors after the start window."""
    placed = path + np.array([MAP_MARGIN_M - path[:, 0].min(), MAP_MARGIN_M - path[:, 1].min(), 0.0])
    scenario = flat_scenario(airframe_name, placed, wind_mps=wind_mps, from_deg=from_deg, turbulence=turbulence)
    outcome = fly_scenario(scenario, placed, seed=seed)
    c = outcome.log.columns
    start = c["t_s"] < START_S
    vertical, lateral = c["vertical_cross_track_m"], c["lateral_cross_track_m"]
    row = {"airframe": airframe_name, "path": kind, "turbulence": turbulence, "wind_mps": wind_mps,
           "wind_from_deg": from_deg, "seed": seed, "termination": outcome.tracking["termination"],
           "duration_s": outcome.log.duration_s, "cpu_time_s": outcome.log.cpu_time_s,
           "min_clearance_m": outcome.tracking["min_clearance_m"]}
    for name, values in (("vertical", vertical), ("lateral", lateral)):
        row[f"{name}_start_max_m"], _ = _abs_stats(values[start])
        row[f"{name}_max_m"], row[f"{name}_p99_m"] = _abs_stats(values[~start])
    return row, np.abs(vertical[~start]), np.abs(lateral[~start])


def ended_at_start(row: dict) -> bool:
    """A flight that ended early inside the start window (the start transient, not the tracking)."""
    return row["termination"] != "goal_reached" and row["duration_s"] < START_S


def _label(row: dict) -> str:
    return f"{row['path']} {row['wind_from_deg']:03.0f}deg s{row['seed']}"


def cell_summary(rows: list[dict], vertical: list[np.ndarray], lateral: list[np.ndarray]) -> dict:
    """One table row: the flights of one airframe, turbulence level and wind case pooled.

    Flights that ended inside the start window are listed and left out of the maxima.
    """
    measured = [r for r in rows if not ended_at_start(r)]
    pooled = {"vertical": [v for r, v in zip(rows, vertical) if not ended_at_start(r)],
              "lateral": [x for r, x in zip(rows, lateral) if not ended_at_start(r)]}
    out = {"flights": len(rows), "measured": len(measured),
           "ended_at_start": [f"{_label(r)}: {r['termination']} at {r['duration_s']:.1f} s" for r in rows if ended_at_start(r)],
           "ended_early": [f"{_label(r)}: {r['termination']} at {r['duration_s']:.1f} s" for r in measured
                           if r["termination"] != "goal_reached"],
           "min_clearance_m": min(r["min_clearance_m"] for r in measured) if measured else None,
           "cpu_time_s": sum(r["cpu_time_s"] for r in rows)}
    for name in ("vertical", "lateral"):
        out[f"{name}_start_max_m"] = max(r[f"{name}_start_max_m"] for r in rows)
        if not measured:
            out[f"{name}_max_m"], out[f"{name}_p99_m"], out[f"{name}_worst"] = None, None, ""
            continue
        worst = max(measured, key=lambda r: r[f"{name}_max_m"])
        out[f"{name}_max_m"] = worst[f"{name}_max_m"]
        out[f"{name}_worst"] = _label(worst)
        out[f"{name}_p99_m"] = float(np.percentile(np.concatenate(pooled[name]), 99))
    return out


def round_up(value_m: float) -> float:
    """The margin written into an airframe file: ``value_m`` rounded up to :data:`ROUND_TO_M`."""
    return ROUND_TO_M * math.ceil(value_m / ROUND_TO_M - 1e-9)


def _cases(airframe_name: str) -> tuple[tuple[str, float, float], ...]:
    """(case, wind speed, wind the limits allow for): calm air; the wind on the planned (still-air)
    limits, as the planner plans today; the wind on the limits it leaves (:func:`in_wind`)."""
    w = WIND_MPS[airframe_name]
    return (("calm", 0.0, 0.0), ("wind", w, 0.0), ("wind_limits", w, w))


def _header() -> str:
    return (f"{'airframe':9s} {'turb':8s} {'case':11s} {'n':>3s} | {'vert max':>8s} {'p99':>6s} {'start':>5s} "
            f"{'worst flight':23s} | {'lat max':>7s} {'p99':>6s} {'start':>5s} {'worst flight':23s} | {'AGL min':>7s}")


def _cell_text(value) -> str:
    return "-" if value is None else f"{value:.2f}"


def _print_cell(airframe: str, turbulence: str, case: str, s: dict) -> None:
    print(f"{airframe:9s} {turbulence:8s} {case:11s} {s['measured']:3d} | {_cell_text(s['vertical_max_m']):>8s} "
          f"{_cell_text(s['vertical_p99_m']):>6s} {s['vertical_start_max_m']:5.2f} {s['vertical_worst']:23s} | "
          f"{_cell_text(s['lateral_max_m']):>7s} {_cell_text(s['lateral_p99_m']):>6s} {s['lateral_start_max_m']:5.2f} "
          f"{s['lateral_worst']:23s} | {_cell_text(s['min_clearance_m']):>7s}", flush=True)
    if s["ended_at_start"]:
        print(f"{'':33s} ! {len(s['ended_at_start'])} flights ended in the start window, left out: "
              f"{'; '.join(s['ended_at_start'][:3])}{'; ...' if len(s['ended_at_start']) > 3 else ''}", flush=True)
    for text in s["ended_early"]:
        print(f"{'':33s} ! ended early (counted): {text}", flush=True)


def run(airframes, seeds: int, directions) -> tuple[list, list, dict]:
    flights, cells, paths_info = [], [], {}
    print(_header())
    for airframe_name in airframes:
        airframe = load_airframe(airframe_name)
        paths = {(kind, allow): limit_path(airframe, kind, allow) for kind in PATHS
                 for allow in {w for _, _, w in _cases(airframe_name)}}
        paths_info[airframe_name] = {f"{kind} wind {allow:g}": info for (kind, allow), (_, info) in paths.items()}
        for turbulence in turbulence_levels():
            seed_list = [1] if turbulence == "none" else list(range(1, seeds + 1))
            for case, wind_mps, allow in _cases(airframe_name):
                winds = [270.0] if wind_mps == 0.0 else list(directions)
                rows, vertical, lateral = [], [], []
                for kind in PATHS:
                    path = paths[(kind, allow)][0]
                    for from_deg in winds:
                        for seed in seed_list:
                            row, v, lat = fly_one(airframe_name, kind, path, turbulence=turbulence, wind_mps=wind_mps,
                                                  from_deg=from_deg, seed=seed)
                            rows.append({"case": case, **row})
                            vertical.append(v)
                            lateral.append(lat)
                summary = cell_summary(rows, vertical, lateral)
                cells.append({"airframe": airframe_name, "turbulence": turbulence, "case": case, "wind_mps": wind_mps,
                              **summary})
                flights.extend(rows)
                _print_cell(airframe_name, turbulence, case, summary)
    margins = {name: {"paths": paths_info[name], **_margins(name, cells)} for name in airframes}
    return flights, cells, margins


MARGIN_CASES = ("calm", "wind_limits")  # the margins hold for paths inside the limits the wind leaves


def _margins(airframe_name: str, cells: list[dict]) -> dict:
    """Per turbulence level: the maximum over :data:`MARGIN_CASES` and its round-up; beside it the
    maximum of the wind on the still-air limits (what the margins would have to be without wind-aware limits)."""
    out: dict = {key: {} for key in ("vertical_measured_m", "lateral_measured_m", "vertical_error_m", "lateral_error_m",
                                     "vertical_still_air_limits_in_wind_m", "lateral_still_air_limits_in_wind_m")}
    for turbulence in turbulence_levels():
        mine = [c for c in cells if c["airframe"] == airframe_name and c["turbulence"] == turbulence]
        for name in ("vertical", "lateral"):
            measured = max(c[f"{name}_max_m"] or 0.0 for c in mine if c["case"] in MARGIN_CASES)
            out[f"{name}_measured_m"][turbulence] = measured
            out[f"{name}_error_m"][turbulence] = round_up(measured)
            out[f"{name}_still_air_limits_in_wind_m"][turbulence] = max(c[f"{name}_max_m"] or 0.0 for c in mine
                                                                        if c["case"] == "wind")
    return out


def _print_margins(margins: dict) -> None:
    print(f"\nmargins for the airframe files' [tracking]: the max over {' and '.join(MARGIN_CASES)}, rounded up to "
          f"{ROUND_TO_M:g} m; (file): the airframe file's value; still-air limits: the max of the wind on them")
    print(f"  {'airframe':9s} {'turbulence':10s} {'vertical m (file)':>18s} {'lateral m (file)':>17s} "
          f"{'still-air limits: vert, lat m':>30s}")
    for airframe_name, m in margins.items():
        try:
            shipped = getattr(load_airframe(airframe_name), "tracking", None)
        except AirframeFileError:  # a file without its [tracking] table yet: the table is printed without it
            shipped = None
        for turbulence in turbulence_levels():
            cells = []
            for name in ("vertical", "lateral"):
                have = "" if shipped is None else f" ({getattr(shipped, f'{name}_error_m')(turbulence):g})"
                cells.append(f"{m[f'{name}_error_m'][turbulence]:g}{have}")
            still = (m["vertical_still_air_limits_in_wind_m"][turbulence], m["lateral_still_air_limits_in_wind_m"][turbulence])
            print(f"  {airframe_name:9s} {turbulence:10s} {cells[0]:>18s} {cells[1]:>17s} {still[0]:14.1f}, {still[1]:.1f}")
        for label, p in m["paths"].items():
            print(f"  {'':9s} {label:24s} R {p['radius_m']:4.0f} m, {p['flight_path_deg']:+6.2f} deg, {p['length_m']:5.0f} m, "
                  f"z {p['z_min_m']:.0f}-{p['z_max_m']:.0f} m")


def by_path(flights: list[dict]) -> list[dict]:
    """The largest errors of each path, airframe and turbulence level over :data:`MARGIN_CASES`."""
    out = []
    keys = sorted({(r["airframe"], r["turbulence"], r["path"]) for r in flights},
                  key=lambda k: (k[0], turbulence_levels().index(k[1]), PATHS.index(k[2])))
    for airframe_name, turbulence, kind in keys:
        rows = [r for r in flights if (r["airframe"], r["turbulence"], r["path"]) == (airframe_name, turbulence, kind)
                and r["case"] in MARGIN_CASES and not ended_at_start(r)]
        if rows:
            out.append({"airframe": airframe_name, "turbulence": turbulence, "path": kind,
                        "vertical_max_m": max(r["vertical_max_m"] for r in rows),
                        "lateral_max_m": max(r["lateral_max_m"] for r in rows)})
    return out


def _print_by_path(rows: list[dict]) -> None:
    print(f"\nby path ({' and '.join(MARGIN_CASES)}): vertical / lateral max, m")
    print(f"  {'airframe':9s} {'turbulence':10s} " + " ".join(f"{kind:>15s}" for kind in PATHS))
    for airframe_name in dict.fromkeys(r["airframe"] for r in rows):
        for turbulence in turbulence_levels():
            mine = {r["path"]: r for r in rows if (r["airframe"], r["turbulence"]) == (airframe_name, turbulence)}
            cells = [f"{mine[k]['vertical_max_m']:.1f} / {mine[k]['lateral_max_m']:.1f}" if k in mine else "-" for k in PATHS]
            print(f"  {airframe_name:9s} {turbulence:10s} " + " ".join(f"{c:>15s}" for c in cells))



def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2 seeds, wind from the west and the south only")
    parser.add_argument("--seeds", type=int, default=None, help="turbulence seeds 1..N (default 5, --quick 2)")
    parser.add_argument("--airframe", choices=AIRFRAMES, action="append", help="only this airframe (repeatable)")
    args = parser.parse_args(argv)
    seeds = args.seeds or (2 if args.quick else 5)
    if seeds < 1:
        parser.error("--seeds must be at least 1")
    directions = QUICK_WIND_FROM_DEG if args.quick else WIND_FROM_DEG
    started = time.time()
    print(f"tracking error on paths at the planned limits (nmpc {RATE_HZ:g} Hz, JSBSim, seeds 1..{seeds}, wind from "
          f"{', '.join(f'{d:g}' for d in directions)} deg; |error| max and p99 in m; start: the first {START_S:g} s)")
    flights, cells, margins = run(args.airframe or AIRFRAMES, seeds, directions)
    paths = by_path(flights)
    _print_by_path(paths)
    _print_margins(margins)
    elapsed_s = time.time() - started
    print(f"  {len(flights)} flights in {elapsed_s:.0f} s wall; load average at the end (1, 5, 15 min): "
          f"{', '.join(f'{x:g}' for x in load_average())} on {os.cpu_count()} cores")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    payload = {"benchmark": "tracking_margins", "date": time.strftime("%Y-%m-%d %H:%M:%S"),
               "command": "python -m bench.bench_tracking_margins" + (" " + " ".join(argv if argv is not None else sys.argv[1:])).rstrip(),
               "python": sys.version.split()[0], "machine": platform.machine(), "load_average": load_average(),
               "wall_time_s": elapsed_s, "seeds": seeds, "wind_from_deg": list(directions), "wind_mps": WIND_MPS,
               "rate_hz": RATE_HZ, "start_s": START_S, "planning_margin": DEFAULT_PLANNING_MARGIN, "round_to_m": ROUND_TO_M,
               "cells": cells, "by_path": paths, "margins": margins, "flights": flights}
    RESULTS.write_text(json.dumps(payload, indent=2, allow_nan=False) + "\n")
    print(f"\nwrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
