"""Measure an airframe's envelope from JSBSim trims: DIR/envelope.json and DIR/envelope.png (--identify: time constants too)."""

from __future__ import annotations

import argparse
import dataclasses
import math

from pipeline.cli.args import output_dir
from pipeline.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("aircraft", metavar="AIRCRAFT", help="airframe name (aircraft/airframes/<name>.toml)")
    parser.add_argument("--altitude-m", type=float, default=None, help="altitude of the sweep (default: the airframe's reference altitude)")
    parser.add_argument("--out", metavar="DIR", required=True, type=output_dir, help="output folder (created if missing)")
    parser.add_argument("--identify", action="store_true", help="also identify the autopilot's first-order time constants (identify.png)")


def _envelope_dict(envelope) -> dict:
    out = {}
    for key, value in dataclasses.asdict(envelope).items():
        out[key] = value
        if key.endswith("_rad"):
            out[key[:-4] + "_deg"] = math.degrees(value)
    return out


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from aircraft.airframe import UnknownAirframeError, apply_margins, load_airframe
    from aircraft.envelope_sweep import measure_envelope, trim_throttle
    from aircraft.types import TrimError
    from pipeline.io import write_bytes_atomic, write_json_atomic
    from pipeline.plots.envelope import envelope_png, identify_png

    try:
        airframe = load_airframe(args.aircraft)
    except UnknownAirframeError as error:
        raise ConfigError(str(error), key="AIRCRAFT") from error
    altitude_m = airframe.measured.altitude_m if args.altitude_m is None else args.altitude_m
    try:
        sweep = measure_envelope(airframe, altitude_m=altitude_m)
    except TrimError as error:
        raise ConfigError(str(error), key="--altitude-m") from error
    m = sweep.measured
    cruise = m.cruise_speed_mps
    speeds = np.linspace(m.stall_speed_mps, m.max_speed_mps, 12)
    gammas = np.linspace(-m.max_descent_rad, m.max_climb_rad, 12)
    level = [trim_throttle(airframe, float(v), 0.0, altitude_m) for v in speeds]
    climb = [trim_throttle(airframe, cruise, float(g), altitude_m) for g in gammas]
    payload = {
        "airframe": airframe.name,
        "altitude_m": altitude_m,
        "measured": _envelope_dict(m),
        "min_turn_radius_m": sweep.min_turn_radius_m,
        "bank_limit_deg": math.degrees(sweep.bank_limit_rad),
        "shipped_measured": _envelope_dict(airframe.measured),
        "shipped_envelope": _envelope_dict(airframe.envelope),
        "envelope_with_margins": _envelope_dict(apply_margins(m, airframe.margins)),
        "margins": _envelope_dict(airframe.margins),
        "trims": [dataclasses.asdict(t) | {"trimmed": t.trimmed} for t in sweep.trials],
    }
    for trial in payload["trims"]:
        trial["throttle"] = trial["throttle"] if trial["trimmed"] else None
    identified = None
    if args.identify:
        from aircraft.identify import identify_time_constants

        identified = identify_time_constants(airframe, altitude_m=altitude_m)
        payload["time_constants"] = {
            s.quantity: {"tau_s": s.tau_s, "fit_rms": s.fit_rms, "step": s.commanded - s.initial}
            for s in (identified.roll, identified.flight_path, identified.airspeed)
        }
    args.out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(args.out / "envelope.json", payload)
    write_bytes_atomic(args.out / "envelope.png", envelope_png(airframe.name, sweep, speeds, level, gammas, climb))
    print(args.out / "envelope.json")
    print(args.out / "envelope.png")
    if identified is not None:
        write_bytes_atomic(args.out / "identify.png", identify_png(airframe.name, identified))
        print(args.out / "identify.png")
    return 0
