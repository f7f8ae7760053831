"""Specific excess power against airspeed from JSBSim trims: how much faster the energy height can rise at the
best-rate speed than at the speed the envelope's climb was measured at.

For each airframe and altitude, the steepest trimmed climb ``gamma(V)`` at airspeeds from 0.75 to 1.05 times
cruise (above 1.2 x stall), found as the envelope sweep finds its climb (:func:`aircraft.envelope_sweep._boundary`
over :func:`aircraft.envelope_sweep.trim_throttle`), and its excess power ``V sin(gamma)``. The ratio of the
best to the one at cruise is what the flown check's energy climb allows above the climb measured at cruise
(``pipeline.flyability.limits.BEST_RATE_EXCESS``; docs/flyability.md, "The flight in the air mass").

Run: ``python -m bench.bench_excess_power`` (prints a table, writes ``bench/results/excess_power.json``).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # allow `python bench/bench_excess_power.py`
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from aircraft import envelope_sweep
from aircraft.airframe import load_airframe
from pipeline.io import write_json_atomic

RESULTS = Path(__file__).resolve().parent / "results" / "excess_power.json"
FACTORS = (0.75, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05)


def measure(name: str, altitude_m: float) -> dict:
    airframe = load_airframe(name)
    table = airframe.measured_table
    stall = float(np.interp(altitude_m, table.altitude_m, table.values("stall_speed_mps")))
    cruise = airframe.margins.cruise_speed_mps
    rows = []
    for factor in FACTORS:
        speed = factor * cruise
        if speed < 1.2 * stall:
            continue

        def trims(gamma: float, speed: float = speed) -> bool:
            return not math.isnan(envelope_sweep.trim_throttle(airframe, speed, gamma, altitude_m))

        try:
            gamma = envelope_sweep._boundary(trims, 0.0, math.radians(30.0), math.radians(0.1), steps=30)  # noqa: SLF001
        except envelope_sweep.TrimError:
            continue
        rows.append({"airspeed_mps": speed, "climb_deg": math.degrees(gamma), "excess_power_mps": speed * math.sin(gamma)})
    at_cruise = next(r["excess_power_mps"] for r in rows if abs(r["airspeed_mps"] - cruise) < 1e-9)
    best = max(rows, key=lambda r: r["excess_power_mps"])
    return {"airframe": name, "altitude_m": altitude_m, "rows": rows, "best_mps": best["excess_power_mps"],
            "best_at_mps": best["airspeed_mps"], "at_cruise_mps": at_cruise, "ratio": best["excess_power_mps"] / at_cruise}


def main() -> int:
    results = [measure(name, altitude) for name in ("aerosonde", "c172p") for altitude in (0.0, 1000.0, 3000.0)]
    print(f"{'airframe':10s} {'alt m':>6s} {'best P_s':>9s} {'at V':>6s} {'cruise P_s':>10s} {'ratio':>6s}")
    for r in results:
        print(f"{r['airframe']:10s} {r['altitude_m']:6.0f} {r['best_mps']:9.2f} {r['best_at_mps']:6.1f} {r['at_cruise_mps']:10.2f} {r['ratio']:6.3f}")
    write_json_atomic(RESULTS, {"results": results, "max_ratio": max(r["ratio"] for r in results)})
    print(RESULTS)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
