"""Tracking benchmark: the default NMPC, the fast and the converged NMPC and L1 on the same paths, in JSBSim.

Paths: a fixed S-curve with a gentle climb per airframe (two 60 deg turns at 1.25 x the minimum
radius, half the maximum climb angle), and the IPSO plan (seed 2) of each built-in flight scenario
(``c172p_valley``, ``uav_hills``). Controllers (:data:`CONTROLLERS`): ``default`` is what scenarios
and the built-in suite fly (the NMPC with its default options), ``fast`` the real-time-iteration
NMPC (:data:`FAST`), ``converged`` the sqpmethod reference (:data:`CONVERGED`), ``l1`` the
baseline; every controller gets the airframe's envelope by altitude, as in scenarios. Accuracy:
every path at 10 Hz in calm air, the S-curves also in moderate turbulence (seed 7 for all). Speed:
the calm S-curves at 5 Hz, with the solve times (wall clock, as logged), the controller's CPU per
step, the CPU real-time factor and the plant-only ceiling of the same
flight (simulated time over the plant's CPU time).

Writes ``bench/results/tracking.json``.

    python -m bench.bench_tracking [--quick] [--speed-only]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from aircraft.airframe import load_airframe
from aircraft.jsbsim_plant import JSBSimPlant
from aircraft.point_mass import PointMassPlant, lags_of
from bench.machine import load_average
from flight.closed_loop import fly, initial_condition
from flight.l1 import L1Controller
from flight.log import tracking_summary
from flight.nmpc_factory import make_nmpc
from flight.paths import s_curve_climb
from flight.reference import reference_from_samples
from pipeline.config.batch_file import default_suite
from pipeline.config.scenario import load_scenario
from pipeline.flying import fly_scenario
from pipeline.planning import plan
from planners.terrain import GaussianPeaksTerrain

RESULTS = Path(__file__).resolve().parent / "results" / "tracking.json"
FLAT = GaussianPeaksTerrain((8000.0, 8000.0), np.array([[4000.0, 4000.0, 0.0, 500.0, 500.0]]))


# The controllers compared: the default (what scenarios and the built-in suite fly: the NMPC with
# its default options), the fast real-time-iteration NMPC, the converged sqpmethod reference
# (the default of 2026-12-13: 30 x 0.2 s, iterated to convergence) and L1.
FAST = {"solver": "rti", "horizon_steps": 15, "dt_s": 0.4, "rk4_substeps": 2, "move_blocks": 8}
CONVERGED = {"solver": "sqpmethod", "horizon_steps": 30, "dt_s": 0.2, "rk4_substeps": 1, "move_blocks": 0}
CONTROLLERS = (("default", "nmpc", None), ("fast", "nmpc", FAST), ("converged", "nmpc", CONVERGED), ("l1", "l1", None))
SPEED_RATE_HZ = 5.0  # most built-in scenarios fly at 5 Hz


def s_curve(envelope, start_z_m: float) -> np.ndarray:
    v = envelope.cruise_speed_mps
    return s_curve_climb(1.25 * envelope.min_turn_radius_m, turn_rad=np.pi / 3, climb_rad=0.5 * envelope.max_climb_rad,
                         lead_in_m=2.0 * v, ramp_m=4.0 * v, start_m=(500.0, 1000.0, start_z_m))


def fly_once(airframe, samples, terrain, controller_name, *, plant_kind="jsbsim", turbulence="none", rate_hz=10.0,
             options=None) -> dict:
    envelope = airframe.envelope
    reference = reference_from_samples(samples)
    # the airframe's envelope by altitude, as scenarios give it (the command bounds read it every step)
    if controller_name == "nmpc":
        controller = make_nmpc(envelope, lags_of(airframe), options, envelope_table=airframe.envelope_table)
    else:
        controller = L1Controller(envelope, envelope_table=airframe.envelope_table)
    if plant_kind == "jsbsim":
        plant = JSBSimPlant(airframe, terrain, turbulence=turbulence)
    else:
        plant = PointMassPlant.from_airframe(airframe, terrain=terrain)
    try:
        log = fly(plant, controller, reference, initial=initial_condition(reference, envelope.cruise_speed_mps),
                  seed=7, controller_rate_hz=rate_hz, goal_radius_m=max(30.0, 0.01 * reference.length_m),
                  max_time_s=2.0 * reference.length_m / envelope.cruise_speed_mps + 60.0, terrain=terrain)
    finally:
        plant.close()
    return {**tracking_summary(log), **_solve_tail(log)}


def _solve_tail(log) -> dict:
    """The first solve and the p95 of the others, wall clock and CPU: what makes the wall-clock p95."""
    k = log.controller_steps
    solved = k["solver_status"] >= 0
    wall, cpu = k["solve_time_s"][solved], k["solve_cpu_time_s"][solved]
    if len(wall) < 2:
        return {"solve_time_first_s": 0.0, "solve_time_p95_after_first_s": 0.0, "solve_cpu_time_p95_after_first_s": 0.0}
    return {"solve_time_first_s": float(wall[0]), "solve_time_p95_after_first_s": float(np.percentile(wall[1:], 95)),
            "solve_cpu_time_p95_after_first_s": float(np.percentile(cpu[1:], 95))}


def cases(quick: bool):
    for name, z in (("c172p", 600.0), ("aerosonde", 200.0)):
        airframe = load_airframe(name)
        yield f"{name} S-curve", airframe, s_curve(airframe.envelope, z), FLAT, "none"
        yield f"{name} S-curve", airframe, s_curve(airframe.envelope, z), FLAT, "moderate"
    if quick:
        return
    for scenario_name in ("uav_hills", "c172p_valley"):
        scenario = load_scenario(scenario_name)
        samples = plan(scenario, seed=2).result.best_path.samples_m
        yield f"{scenario_name} (ipso seed 2)", load_airframe(scenario.aircraft.name), samples, scenario.terrain, "none"


def _row(label, controller, t) -> str:
    return (f"{label:28s} {controller:9s} {t['termination']:13s} {t['cross_track_rms_m']:7.3f} {t['cross_track_max_m']:7.3f} "
            f"{1e3 * t['solve_time_median_s']:7.3f} {1e3 * t['solve_time_p95_s']:7.3f} {t['fallbacks']:4d} "
            f"{t['cpu_real_time_factor']:7.1f}")


def accuracy(quick: bool, rows: list) -> None:
    print(f"{'path':28s} {'ctrl':9s} {'end':13s} {'RMS m':>7s} {'max m':>7s} {'med ms':>7s} {'p95 ms':>7s} {'fb':>4s} "
          f"{'cpuRTF':>7s}   (JSBSim, 10 Hz)")
    for label, airframe, samples, terrain, turbulence in cases(quick):
        label = f"{label} {turbulence}"
        results = {}
        for name, controller, options in CONTROLLERS:
            t = fly_once(airframe, samples, terrain, controller, turbulence=turbulence, options=options)
            results[name] = t
            rows.append({"table": "accuracy", "path": label, "controller": name, "turbulence": turbulence,
                         "rate_hz": 10.0, **t})
            print(_row(label, name, t), flush=True)
        l1, converged = results["l1"]["cross_track_rms_m"], results["converged"]["cross_track_rms_m"]
        for name in ("default", "fast"):
            rms = results[name]["cross_track_rms_m"]
            print(f"{'':28s} {name}: {100 * (1 - rms / max(l1, 1e-12)):.0f} % below L1, "
                  f"{100 * (rms / max(converged, 1e-12) - 1):+.0f} % against the converged NMPC")


def speed(rows: list) -> None:
    print(f"\nclosed-loop speed in JSBSim (calm S-curves, {SPEED_RATE_HZ:g} Hz): where the CPU time goes")
    print(f"  {'airframe':10s} {'ctrl':9s} {'RMS m':>6s} {'solve med':>9s} {'p95 ms':>7s} {'cpu med':>7s} {'cpu p95':>7s} "
          f"{'first':>6s} {'step ms':>7s} {'cpuRTF':>6s} {'plant':>6s} {'ctrl':>6s} {'rest':>6s} {'plant-only':>10s} "
          f"{'of ceiling':>10s}")
    for name, z in (("c172p", 600.0), ("aerosonde", 200.0)):
        airframe = load_airframe(name)
        medians = {}
        for label, controller, options in CONTROLLERS:
            t = fly_once(airframe, s_curve(airframe.envelope, z), FLAT, controller, rate_hz=SPEED_RATE_HZ, options=options)
            step_ms = 1e3 * t["controller_cpu_s"] / max(t["controller_steps"], 1)
            ceiling = t["plant_only_cpu_real_time_factor"]
            medians[label] = t["solve_time_median_s"]
            rows.append({"table": "speed", "path": f"{name} S-curve", "controller": label, "turbulence": "none",
                         "rate_hz": SPEED_RATE_HZ, "controller_step_mean_s": step_ms / 1e3,
                         "fraction_of_plant_only": t["cpu_real_time_factor"] / ceiling if ceiling else 0.0, **t})
            print(f"  {name:10s} {label:9s} {t['cross_track_rms_m']:6.3f} {1e3 * t['solve_time_median_s']:9.3f} "
                  f"{1e3 * t['solve_time_p95_s']:7.3f} {1e3 * t['solve_cpu_time_median_s']:7.3f} "
                  f"{1e3 * t['solve_cpu_time_p95_after_first_s']:7.3f} {1e3 * t['solve_time_first_s']:6.2f} "
                  f"{step_ms:7.3f} {t['cpu_real_time_factor']:6.0f} "
                  f"{100 * t['plant_cpu_share']:5.0f}% {100 * t['controller_cpu_share']:5.0f}% "
                  f"{100 * t['loop_cpu_share']:5.0f}% {ceiling:10.0f} {rows[-1]['fraction_of_plant_only']:10.2f}", flush=True)
        ratio = medians["converged"] / max(medians["fast"], 1e-12)
        rows.append({"table": "solve_ratio", "path": f"{name} S-curve", "converged_over_fast_median": ratio})
        print(f"  {name:10s} fast NMPC solve median {ratio:.1f}x faster than the converged sqpmethod NMPC")
    print("  (solve med, p95 ms: wall clock, as logged; cpu med, cpu p95: the solve's CPU time, the p95 without the\n"
          "   first solve; first: the first solve's wall clock, ms;\n"
          "   step ms = controller CPU per step, projection and parameters included; shares of the loop's CPU:\n"
          "   plant = JSBSim + autopilot, ctrl = controller steps, rest = log and loop; plant-only = the loop's\n"
          "   ceiling with a free controller and free logging, in the same flight; of ceiling = cpuRTF / plant-only)")


SUITE_SEED = 0  # the planners' seed of these flights (the suite's own seeds come from its root seed)


def suite_speed(rows: list, quick: bool) -> None:
    """The built-in suite's scenarios as users fly them: each scenario's default controller, rate, plant,
    wind and turbulence (``pipeline.flying.fly_scenario``), on its IPSO plan (refined, as the suite)."""
    names = default_suite().scenarios
    print(f"\nthe built-in suite's flights (ipso seed {SUITE_SEED}, each scenario's own settings): where the CPU time goes")
    print(f"  {'scenario':15s} {'aircraft':9s} {'Hz':>3s} {'solve med':>9s} {'p95 ms':>7s} {'step ms':>7s} {'cpuRTF':>6s} "
          f"{'plant':>6s} {'ctrl':>6s} {'rest':>6s} {'plant-only':>10s} {'of ceiling':>10s}")
    for name in names[:2] if quick else names:
        scenario = load_scenario(name)
        samples = plan(scenario, planner="ipso", seed=SUITE_SEED).result.best_path.samples_m
        t = fly_scenario(scenario, samples, seed=SUITE_SEED).tracking
        step_ms = 1e3 * t["controller_cpu_s"] / max(t["controller_steps"], 1)
        ceiling = t["plant_only_cpu_real_time_factor"]
        fraction = t["cpu_real_time_factor"] / ceiling if ceiling else 0.0
        rows.append({"table": "suite_speed", "path": name, "controller_step_mean_s": step_ms / 1e3,
                     "fraction_of_plant_only": fraction, **t})
        print(f"  {name:15s} {scenario.aircraft.name:9s} {t['controller_rate_hz']:3.0f} "
              f"{1e3 * t['solve_time_median_s']:9.3f} {1e3 * t['solve_time_p95_s']:7.3f} {step_ms:7.3f} "
              f"{t['cpu_real_time_factor']:6.0f} {100 * t['plant_cpu_share']:5.0f}% {100 * t['controller_cpu_share']:5.0f}% "
              f"{100 * t['loop_cpu_share']:5.0f}% {ceiling:10.0f} {fraction:10.2f}", flush=True)



def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="S-curves only (no planned scenario paths)")
    parser.add_argument("--speed-only", action="store_true", help="only the closed-loop speed table")
    args = parser.parse_args(argv)
    rows: list = []
    if not args.speed_only:
        accuracy(args.quick, rows)
    speed(rows)
    suite_speed(rows, args.quick)
    print(f"  load average at the end (1, 5, 15 min): {', '.join(f'{x:g}' for x in load_average())} "
          f"on {os.cpu_count()} cores")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    payload = {"benchmark": "tracking", "date": time.strftime("%Y-%m-%d %H:%M:%S"), "python": sys.version.split()[0],
               "machine": platform.machine(), "load_average": load_average(), "fast": FAST, "converged": CONVERGED, "rows": rows}
    RESULTS.write_text(json.dumps(payload, indent=2, allow_nan=False) + "\n")
    print(f"\nwrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
