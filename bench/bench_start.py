"""The start of a flight in wind: airspeed and cross-track over the first seconds (docs/flight.md, "The start in the air mass").

Per airframe (``c172p`` 12 m/s, ``aerosonde`` 10 m/s of wind: ``bench.bench_tracking_margins.WIND_MPS``) a
straight eastbound path at the airframe's clearance above flat ground, level or climbing at
:data:`CLIMB_SHARE` of the airframe's climb limit, the wind from 0, 90 (a headwind), 180 and 270 deg (a
tailwind); flown with ``pipeline.flying.fly_scenario`` for the first :data:`bench.bench_tracking_margins.START_S`
seconds by the NMPC and L1 (5 Hz) on JSBSim and the point-mass plant; and on JSBSim with the NMPC in light
turbulence, seeds 1..5 (level). Measured per flight from the 20 Hz log: the largest airspeed change from the
flight speed at the start's altitude, the lowest airspeed, the largest lateral and vertical cross-track error;
in turbulence the lowest airspeed over the seeds against the minimum operating speed there, and the stalls.

Writes ``bench/results/start.json``. 104 flights, about 15 CPU seconds.

    python -m bench.bench_start
"""

from __future__ import annotations

import dataclasses
import json
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

from aircraft.airframe import load_airframe
from bench.bench_tracking_margins import MAP_MARGIN_M, START_S, WIND_MPS, flat_scenario
from pipeline.flying import fly_scenario

RESULTS = Path(__file__).resolve().parent / "results" / "start.json"
AIRFRAMES = ("aerosonde", "c172p")
DIRECTIONS_DEG = (0.0, 90.0, 180.0, 270.0)
CLIMB_SHARE = 0.4  # the climbing path's angle, of the airframe's climb limit at the start
TURBULENCE_SEEDS = range(1, 6)


def straight_path(airframe_name: str, climb_rad: float) -> np.ndarray:
    """Eastbound from the airframe's clearance, long enough for the start window with the strongest tailwind."""
    airframe = load_airframe(airframe_name)
    length_m = (START_S + 5.0) * (airframe.envelope.cruise_speed_mps + WIND_MPS[airframe_name])
    s = np.linspace(0.0, length_m, 300)
    start = np.array([MAP_MARGIN_M, MAP_MARGIN_M, airframe.envelope.min_clearance_m])
    return start + s[:, None] * np.array([math.cos(climb_rad), 0.0, math.sin(climb_rad)])


def fly_start(airframe_name: str, path: np.ndarray, *, from_deg: float, controller: str, plant: str,
              turbulence: str = "none", seed: int = 1) -> dict:
    """One flight of the start window and its numbers."""
    scenario = flat_scenario(airframe_name, path, wind_mps=WIND_MPS[airframe_name], from_deg=from_deg, turbulence=turbulence)
    scenario = dataclasses.replace(scenario, flight=dataclasses.replace(scenario.flight, max_time_s=START_S))
    outcome = fly_scenario(scenario, path, controller=controller, plant=plant, seed=seed)
    c = outcome.log.columns
    here = load_airframe(airframe_name).envelope_table.at(float(path[0, 2]))
    return {"airframe": airframe_name, "controller": controller, "plant": plant, "wind_from_deg": from_deg,
            "turbulence": turbulence, "seed": seed, "termination": outcome.log.termination.value,
            "duration_s": outcome.log.duration_s, "flight_speed_mps": here.cruise_speed_mps,
            "min_operating_speed_mps": here.min_speed_mps,
            "airspeed_change_max_mps": float(np.max(np.abs(c["airspeed_mps"] - here.cruise_speed_mps))),
            "airspeed_min_mps": float(np.min(c["airspeed_mps"])),
            "lateral_max_m": float(np.max(np.abs(c["lateral_cross_track_m"]))),
            "vertical_max_m": float(np.max(np.abs(c["vertical_cross_track_m"])))}


COMBINATIONS = (("jsbsim", "nmpc"), ("jsbsim", "l1"), ("point-mass", "nmpc"), ("point-mass", "l1"))


def _cell(row: dict) -> str:
    if row["termination"] not in ("timeout", "goal_reached"):
        return f"{row['termination']} {row['duration_s']:.1f} s"
    return f"{row['airspeed_change_max_mps']:.2f}/{row['lateral_max_m']:.2f}/{row['vertical_max_m']:.2f}"


def run() -> list[dict]:
    rows = []
    print(f"the first {START_S:g} s of a straight eastbound path in wind (from 90 deg: a headwind); per plant and "
          "controller: airspeed change max m/s / lateral max m / vertical max m")
    print(f"{'airframe':9s} {'path':5s} {'from':>4s} | " + " ".join(f"{p + ' ' + c:>17s}" for p, c in COMBINATIONS))
    for name in AIRFRAMES:
        climb_limit_rad = float(load_airframe(name).envelope.max_climb_rad)
        for label, climb_rad in (("level", 0.0), ("climb", CLIMB_SHARE * climb_limit_rad)):
            path = straight_path(name, climb_rad)
            for from_deg in DIRECTIONS_DEG:
                flown = [{"path": label, **fly_start(name, path, from_deg=from_deg, controller=controller, plant=plant)}
                         for plant, controller in COMBINATIONS]
                rows += flown
                print(f"{name:9s} {label:5s} {from_deg:4.0f} | " + " ".join(f"{_cell(r):>17s}" for r in flown), flush=True)
    print(f"\nlight turbulence, JSBSim, NMPC, level, seeds {TURBULENCE_SEEDS[0]}..{TURBULENCE_SEEDS[-1]}: lowest airspeed "
          "against the minimum operating speed there, m/s")
    for name in AIRFRAMES:
        path = straight_path(name, 0.0)
        for from_deg in DIRECTIONS_DEG:
            seeds = [{"path": "level", **fly_start(name, path, from_deg=from_deg, controller="nmpc", plant="jsbsim",
                                                   turbulence="light", seed=seed)} for seed in TURBULENCE_SEEDS]
            rows += seeds
            stalls = sum(r["termination"] == "stall" for r in seeds)
            print(f"{name:9s} from {from_deg:3.0f}: V min {min(r['airspeed_min_mps'] for r in seeds):6.2f} "
                  f"(minimum operating {seeds[0]['min_operating_speed_mps']:.2f}), lateral max "
                  f"{max(r['lateral_max_m'] for r in seeds):6.2f}, {stalls} of {len(seeds)} stalled", flush=True)
    return rows


def main(argv=None) -> int:
    started = time.time()
    rows = run()
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    payload = {"benchmark": "start", "date": time.strftime("%Y-%m-%d %H:%M:%S"), "command": "python -m bench.bench_start",
               "python": sys.version.split()[0], "machine": platform.machine(), "wall_time_s": time.time() - started,
               "start_s": START_S, "wind_mps": WIND_MPS, "climb_share": CLIMB_SHARE, "flights": rows}
    RESULTS.write_text(json.dumps(payload, indent=2, allow_nan=False) + "\n")
    print(f"\n{len(rows)} flights in {time.time() - started:.0f} s wall; wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
