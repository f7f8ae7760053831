"""Tracking benchmark: NMPC against L1 on the same paths, in JSBSim and on the point-mass model.

Paths: a fixed S-curve with a gentle climb per airframe (two 60 deg turns at 1.25 x the minimum
radius, half the maximum climb angle), and the IPSO plan (seed 2) of each built-in flight scenario
(``c172p_valley``, ``uav_hills``). Each path is flown by the NMPC and by L1 at 10 Hz in calm air,
and the S-curves also in moderate turbulence. Speed rows fly the calm S-curves in JSBSim with the
NMPC in real-time iteration at 5 Hz (the default 30 x 0.2 s horizon and a 15 x 0.4 s one) and
L1 at 10 Hz, and say where the time goes (plant, controller, solver, the rest); then the c172p
S-curve on the point-mass plant (no JSBSim cost), at 10 Hz and with real-time iteration at 5 Hz.
Real-time factors are simulated time over wall time and over process CPU time (the machine may be
shared); solve times are wall-clock as logged.

Reports cross-track RMS and max, solve time median/p95/max, real-time factor (wall and CPU),
and the NMPC's RMS reduction against L1. Writes ``bench/results/tracking.json``.

    python -m bench.bench_tracking [--quick]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

from aircraft.airframe import load_airframe
from aircraft.jsbsim_plant import JSBSimPlant
from aircraft.point_mass import PointMassPlant, lags_of
from flight.closed_loop import fly, initial_condition
from flight.l1 import L1Controller
from flight.log import tracking_summary
from flight.nmpc import NMPCController
from flight.paths import s_curve_climb
from flight.reference import reference_from_samples
from pipeline.config.scenario import load_scenario
from pipeline.planning import plan
from planners.terrain import GaussianPeaksTerrain

RESULTS = Path(__file__).resolve().parent / "results" / "tracking.json"
FLAT = GaussianPeaksTerrain((8000.0, 8000.0), np.array([[4000.0, 4000.0, 0.0, 500.0, 500.0]]))


# Speed rows: the default NMPC (N = 30 intervals of 0.2 s) and a faster one with the same 6 s horizon
# in 15 intervals of 0.4 s (2 RK4 sub-steps each), both in real-time iteration at 5 Hz, and L1.
SPEED_CONFIGURATIONS = (
    ("nmpc RTI 5 Hz, 30 x 0.2 s", "nmpc", 5.0, {"real_time_iteration": True}),
    ("nmpc RTI 5 Hz, 15 x 0.4 s", "nmpc", 5.0,
     {"real_time_iteration": True, "horizon_steps": 15, "dt_s": 0.4, "rk4_substeps": 2}),
    ("l1 10 Hz", "l1", 10.0, None),
)


def s_curve(envelope, start_z_m: float) -> np.ndarray:
    v = envelope.cruise_speed_mps
    return s_curve_climb(1.25 * envelope.min_turn_radius_m, turn_rad=np.pi / 3, climb_rad=0.5 * envelope.max_climb_rad,
                         lead_in_m=2.0 * v, ramp_m=4.0 * v, start_m=(500.0, 1000.0, start_z_m))


def fly_once(airframe, samples, terrain, controller_name, *, plant_kind="jsbsim", turbulence="none", rate_hz=10.0,
             options=None) -> dict:
    envelope = airframe.envelope
    reference = reference_from_samples(samples)
    if controller_name == "nmpc":
        controller = NMPCController(envelope, lags_of(airframe), options)
    else:
        controller = L1Controller(envelope)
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
    return tracking_summary(log)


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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="S-curves only (no planned scenario paths)")
    args = parser.parse_args(argv)
    rows = []
    header = (f"{'path':28s} {'turb':8s} {'ctrl':5s} {'end':13s} {'RMS m':>7s} {'max m':>7s} {'med ms':>7s} "
              f"{'p95 ms':>7s} {'max ms':>7s} {'RTF':>6s} {'cpuRTF':>7s}")
    print(header)
    print("-" * len(header))
    for label, airframe, samples, terrain, turbulence in cases(args.quick):
        pair = {}
        for controller in ("nmpc", "l1"):
            t = fly_once(airframe, samples, terrain, controller, turbulence=turbulence)
            pair[controller] = t
            rows.append({"path": label, "plant": "jsbsim", "turbulence": turbulence, "rate_hz": 10.0, **t})
            print(f"{label:28s} {turbulence:8s} {controller:5s} {t['termination']:13s} {t['cross_track_rms_m']:7.3f} "
                  f"{t['cross_track_max_m']:7.3f} {1e3 * t['solve_time_median_s']:7.2f} {1e3 * t['solve_time_p95_s']:7.2f} "
                  f"{1e3 * t['solve_time_max_s']:7.2f} {t['real_time_factor']:6.1f} {t['cpu_real_time_factor']:7.1f}",
                  flush=True)
        reduction = 1.0 - pair["nmpc"]["cross_track_rms_m"] / max(pair["l1"]["cross_track_rms_m"], 1e-12)
        rows[-2]["rms_reduction_vs_l1"] = reduction
        print(f"{'':28s} {'':8s} NMPC RMS {100 * reduction:.0f} % below L1")
    print("\nclosed-loop speed in JSBSim (calm S-curves): where the CPU time goes")
    speed_header = (f"  {'airframe':10s} {'configuration':30s} {'RMS m':>6s} {'solve ms':>8s} {'cpuRTF':>6s} "
                    f"{'plant':>6s} {'ctrl':>6s} {'solver':>6s} {'rest':>6s} {'plant-only RTF':>14s}")
    print(speed_header)
    for name, z in (("c172p", 600.0), ("aerosonde", 200.0)):
        airframe = load_airframe(name)
        for label, controller, rate, options in SPEED_CONFIGURATIONS:
            t = fly_once(airframe, s_curve(airframe.envelope, z), FLAT, controller, rate_hz=rate, options=options)
            rows.append({"path": f"{name} S-curve", "plant": "jsbsim", "turbulence": "none", "rate_hz": rate,
                         "label": label, **t})
            print(f"  {name:10s} {label:30s} {t['cross_track_rms_m']:6.3f} {1e3 * t['solve_time_median_s']:8.2f} "
                  f"{t['cpu_real_time_factor']:6.0f} {100 * t['plant_cpu_share']:5.0f}% "
                  f"{100 * t['controller_cpu_share']:5.0f}% {100 * t['solver_cpu_share']:5.0f}% "
                  f"{100 * t['loop_cpu_share']:5.0f}% {t['plant_only_cpu_real_time_factor']:14.0f}", flush=True)
    print("  (shares of the loop's CPU time: plant = JSBSim + autopilot at 120 Hz, ctrl = controller steps,\n"
          "   solver = its CasADi solves, rest = logging and the loop; plant-only RTF = the ceiling with a free\n"
          "   controller and free logging)")
    print("\nclosed-loop speed without JSBSim (c172p S-curve on the point-mass plant):")
    c172p = load_airframe("c172p")
    for label, rate, options in (("nmpc 10 Hz", 10.0, None), ("nmpc RTI 5 Hz", 5.0, {"real_time_iteration": True}),
                                 ("l1 10 Hz", 10.0, None)):
        controller = "l1" if label.startswith("l1") else "nmpc"
        t = fly_once(c172p, s_curve(c172p.envelope, 600.0), FLAT, controller, plant_kind="point-mass", rate_hz=rate,
                     options=options)
        rows.append({"path": "c172p S-curve", "plant": "point-mass", "turbulence": "none", "rate_hz": rate,
                     "label": label, **t})
        print(f"  {label:14s} RMS {t['cross_track_rms_m']:.3f} m, solve median {1e3 * t['solve_time_median_s']:.2f} ms, "
              f"{t['real_time_factor']:.0f}x real time (wall), {t['cpu_real_time_factor']:.0f}x (CPU)")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    payload = {"benchmark": "tracking", "date": time.strftime("%Y-%m-%d %H:%M:%S"), "python": sys.version.split()[0],
               "machine": platform.machine(), "rows": rows}
    RESULTS.write_text(json.dumps(payload, indent=2, allow_nan=False) + "\n")
    print(f"\nwrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
