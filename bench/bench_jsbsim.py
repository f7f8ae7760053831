"""JSBSim speed: raw steps per second, and the real-time factor of a 60 s flight under the autopilot.

Run: ``python -m bench.bench_jsbsim``. Prints a table and writes ``bench/results/jsbsim.json``.
For each airframe: (1) bare ``FGFDMExec.run()`` steps/s after trim (JSBSim alone), (2) the
JSBSimPlant with autopilot, terrain write and termination check per step, flying a 60 s pattern
(level, 30 deg turn, 5 deg climb), as simulated seconds per wall-clock second and per CPU second
(``time.process_time``: the measure that survives a shared, loaded machine), once with ``step``
(a state object every 120 Hz step) and once with ``advance(command, 6)`` (a state every 20 Hz, as
the closed loop does between log rows).
"""

from __future__ import annotations

import json
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from aircraft import jsbsim_adapter as js
from aircraft.airframe import AIRFRAMES, load_airframe
from aircraft.jsbsim_plant import JSBSimPlant
from aircraft.types import Command, InitialCondition

RESULTS = Path(__file__).resolve().parent / "results" / "jsbsim.json"


class _Flat:
    def height(self, x_m, y_m):
        return 0.0


def bare_steps_per_s(airframe, steps: int = 24_000) -> float:
    fdm = js.create_fdm(airframe.jsbsim_model, airframe.model_dir, 1.0 / 120.0)
    initial = InitialCondition(np.array([0.0, 0.0, 1000.0]), 0.0, 0.0, airframe.margins.cruise_speed_mps)
    js.set_initial_condition(fdm, initial, js.GeodeticReference(), 0.0)
    js.trim(fdm, "for the benchmark")
    start = time.process_time()
    for _ in range(steps):
        fdm.run()
    return steps / (time.process_time() - start)


def plant_flight(airframe, duration_s: float = 60.0, chunk: int = 1) -> dict:
    """The 60 s pattern with ``step`` (``chunk`` 1) or ``advance(command, chunk)``."""
    plant = JSBSimPlant(airframe, _Flat())
    cruise = airframe.margins.cruise_speed_mps
    plant.reset(InitialCondition(np.array([0.0, 0.0, 1000.0]), 0.0, 0.0, cruise), seed=0)
    steps = int(round(duration_s / plant.dt_s))
    schedule = [Command(0.0, 0.0, cruise), Command(math.radians(30.0), 0.0, cruise), Command(0.0, math.radians(5.0), cruise)]
    start, cpu_start = time.perf_counter(), time.process_time()
    for k in range(0, steps, chunk):
        command = schedule[min(3 * k // steps, 2)]
        if chunk == 1:
            plant.step(command)
        else:
            plant.advance(command, min(chunk, steps - k))
    wall_s, cpu_s = time.perf_counter() - start, time.process_time() - cpu_start
    return {"steps": steps, "wall_s": wall_s, "cpu_s": cpu_s, "steps_per_s": steps / wall_s,
            "steps_per_cpu_s": steps / cpu_s, "real_time_factor": duration_s / wall_s,
            "cpu_real_time_factor": duration_s / cpu_s,
            "termination": None if plant.termination is None else plant.termination.value}


def main() -> int:
    rows = []
    for name in AIRFRAMES:
        airframe = load_airframe(name)
        bare = bare_steps_per_s(airframe)
        flight = plant_flight(airframe)
        chunked = plant_flight(airframe, chunk=6)
        rows.append({"airframe": name, "dt_s": 1.0 / 120.0, "bare_steps_per_cpu_s": bare,
                     "bare_cpu_real_time_factor": bare / 120.0,
                     **{f"plant_{k}": v for k, v in flight.items()},
                     **{f"advance6_{k}": v for k, v in chunked.items()}})
    print("CPU time (time.process_time); wall in brackets")
    print(f"{'airframe':<10} {'bare steps/s':>13} {'bare x RT':>10} {'step() x RT':>18} {'advance(6) x RT':>18} {'overhead':>9}")
    for r in rows:
        print(f"{r['airframe']:<10} {r['bare_steps_per_cpu_s']:>13,.0f} {r['bare_cpu_real_time_factor']:>10,.0f} "
              f"{r['plant_cpu_real_time_factor']:>8,.0f} ({r['plant_real_time_factor']:>6,.0f}) "
              f"{r['advance6_cpu_real_time_factor']:>8,.0f} ({r['advance6_real_time_factor']:>6,.0f}) "
              f"{r['bare_steps_per_cpu_s'] / r['advance6_steps_per_cpu_s']:>8.1f}x")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    payload = {"python": platform.python_version(), "machine": platform.machine(), "results": rows}
    RESULTS.write_text(json.dumps(payload, indent=2, allow_nan=False) + "\n")
    print(RESULTS)
    return 0


if __name__ == "__main__":
    sys.exit(main())
