"""Sustained vertical gusts of JSBSim's turbulence: the climb (and descent) a plan must leave unused.

A plan that climbs at its planned limit has the airframe's spare climb rate (its excess power above the
planned climb) to recover what a downdraft takes; a downdraft that outlasts the controller's patience
leaves the flight below its plan. For each turbulence level, each airframe at its cruise speed and each
height above the ground, straight level flights in JSBSim's Milspec (Dryden) turbulence over flat ground
log the air mass's vertical velocity (``wind_z_mps``, gusts included); the statistic is the 99th
percentile over time of the downdraft averaged over a moving window (10 s: longer than the flight-path
loop's response and than a gust the NMPC's horizon sees through). JSBSim's Milspec model sets the
gusts' intensity by the altitude above sea level (from 2000 ft its high-altitude table: light
turbulence at 950 m gave a 2.3 m/s standard deviation where 50 m gave 0.5), so the flights are at a
series of altitudes, 150 m above a plateau. ``pipeline.flyability.limits.CLIMB_RESERVE_MPS`` holds the
rounded-up maxima over both airframes by altitude (docs/algorithms.md, "Margins for the flight").

Run: ``python -m bench.bench_turbulence_reserve`` (prints a table, writes ``bench/results/turbulence_reserve.json``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.config.scenario import load_scenario, with_aircraft
from pipeline.flying import fly_scenario
from pipeline.io import write_json_atomic

RESULTS = Path(__file__).resolve().parent / "results" / "turbulence_reserve.json"
ALTITUDES_M = (150.0, 300.0, 600.0, 1000.0, 1500.0, 2500.0, 4000.0)  # above sea level, 150 m above the plateau
ABOVE_GROUND_M = 150.0
LEVELS = ("light", "moderate", "severe")
SEEDS = (1, 2)
WINDOW_S = 10.0


def moving_mean(t: np.ndarray, values: np.ndarray, window_s: float) -> np.ndarray:
    lo = np.searchsorted(t, t - 0.5 * window_s)
    hi = np.searchsorted(t, t + 0.5 * window_s, side="right")
    total = np.concatenate([[0.0], np.cumsum(values)])
    return (total[hi] - total[lo]) / np.maximum(hi - lo, 1)


FLAT = """name = "flat_strip"
[terrain]
kind = "gaussian"
size_m = [30000.0, 2000.0]
ceiling_m = 4200.0
peaks = [ { x_m = 15000.0, y_m = 1000.0, h_m = PLATEAU, sx_m = 1.0e6, sy_m = 1.0e6 } ]
[start]
position_m = [500.0, 1000.0, START]
[goal]
position_m = [29500.0, 1000.0, START]
[limits]
mode = "aircraft"
[aircraft]
name = "aerosonde"
[controller]
name = "nmpc"
rate_hz = 5.0
"""


def measure(airframe: str, level: str, altitude_m: float, folder: Path) -> dict:
    file = folder / "flat_strip.toml"
    plateau = max(altitude_m - ABOVE_GROUND_M, 0.0)
    file.write_text(FLAT.replace("PLATEAU", f"{plateau:.1f}").replace("START", f"{altitude_m:.1f}"), encoding="utf-8")
    scenario = with_aircraft(load_scenario(file), airframe)
    length_m = 480.0 * scenario_speed(airframe)  # eight minutes of flight
    path = np.column_stack([np.linspace(500.0, 500.0 + length_m, 400), np.full(400, 1000.0), np.full(400, altitude_m)])
    downdrafts = []
    for seed in SEEDS:
        flight = fly_scenario(scenario, path, seed=seed, turbulence=level)
        c = flight.log.columns
        t, wz = np.asarray(c["t_s"]), np.asarray(c["wind_z_mps"])
        keep = t > WINDOW_S  # the gust filters' first seconds
        downdrafts.append(-moving_mean(t, wz, WINDOW_S)[keep])
    sustained = np.concatenate(downdrafts)
    return {"airframe": airframe, "turbulence": level, "altitude_m": altitude_m,
            "p99_downdraft_mps": float(np.percentile(sustained, 99)), "max_downdraft_mps": float(sustained.max())}


def scenario_speed(airframe: str) -> float:
    from aircraft.airframe import load_airframe  # noqa: PLC0415

    return load_airframe(airframe).envelope.cruise_speed_mps


def main() -> int:
    import tempfile  # noqa: PLC0415

    with tempfile.TemporaryDirectory() as folder:
        rows = [measure(a, level, h, Path(folder)) for a in ("aerosonde", "c172p") for level in LEVELS for h in ALTITUDES_M]
    print(f"{'airframe':10s} {'turbulence':10s} {'alt m':>6s} {'p99 10 s downdraft':>19s} {'max':>6s}")
    for r in rows:
        print(f"{r['airframe']:10s} {r['turbulence']:10s} {r['altitude_m']:6.0f} {r['p99_downdraft_mps']:19.2f} {r['max_downdraft_mps']:6.2f}")
    worst = {level: [max(r["p99_downdraft_mps"] for r in rows if r["turbulence"] == level and r["altitude_m"] == h)
                     for h in ALTITUDES_M] for level in LEVELS}
    print("p99 over both airframes by altitude", ALTITUDES_M, {k: [round(v, 2) for v in vs] for k, vs in worst.items()})
    write_json_atomic(RESULTS, {"rows": rows, "window_s": WINDOW_S, "altitudes_m": ALTITUDES_M, "p99_by_level_mps": worst})
    print(RESULTS)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
