"""Measure an airframe's envelope from JSBSim trims: DIR/envelope.json and DIR/envelope.png (--identify: time constants too)."""

from __future__ import annotations

import argparse
import dataclasses
import io
import math
from pathlib import Path

from pipeline.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("aircraft", metavar="AIRCRAFT", help="airframe name (aircraft/airframes/<name>.toml)")
    parser.add_argument("--altitude-m", type=float, default=None, help="altitude of the sweep (default: the airframe's reference altitude)")
    parser.add_argument("--out", metavar="DIR", required=True, type=Path, help="output folder (created if missing)")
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
    write_bytes_atomic(args.out / "envelope.png", _plot_envelope(airframe.name, sweep, speeds, level, gammas, climb))
    print(args.out / "envelope.json")
    print(args.out / "envelope.png")
    if identified is not None:
        write_bytes_atomic(args.out / "identify.png", _plot_identify(airframe.name, identified))
        print(args.out / "identify.png")
    return 0


def _png(fig) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=130)
    return buffer.getvalue()


def _plot_envelope(name, sweep, speeds, level, gammas, climb) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    m = sweep.measured
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    a.plot(speeds, level, "o-", color="tab:blue", label="level-flight trim")
    failed = [t.airspeed_mps for t in sweep.trials if t.flight_path_rad == 0.0 and not t.trimmed]
    a.plot(failed, np.zeros(len(failed)), "x", color="tab:red", label="no trim (bisection)")
    a.axvline(m.stall_speed_mps, color="tab:red", ls="--", label=f"stall {m.stall_speed_mps:.1f} m/s")
    a.axvline(m.max_speed_mps, color="tab:purple", ls="--", label=f"max {m.max_speed_mps:.1f} m/s")
    a.axvline(m.cruise_speed_mps, color="tab:green", ls=":", label=f"cruise {m.cruise_speed_mps:.1f} m/s")
    a.set(xlabel="true airspeed [m/s]", ylabel="trim throttle [-]", title="level flight", ylim=(-0.05, 1.05))
    a.legend(fontsize=8)
    b.plot(np.degrees(gammas), climb, "o-", color="tab:blue", label=f"trim at {m.cruise_speed_mps:.0f} m/s")
    b.axvline(math.degrees(m.max_climb_rad), color="tab:red", ls="--", label=f"max climb {math.degrees(m.max_climb_rad):.2f}°")
    b.axvline(-math.degrees(m.max_descent_rad), color="tab:purple", ls="--", label=f"steepest descent {-math.degrees(m.max_descent_rad):.2f}°")
    b.set(xlabel="flight-path angle [deg]", ylabel="trim throttle [-]", title="climb and descent at cruise", ylim=(-0.05, 1.05))
    b.legend(fontsize=8)
    fig.suptitle(
        f"{name}: envelope from JSBSim trims at {m.altitude_m:.0f} m "
        f"(min turn radius {sweep.min_turn_radius_m:.0f} m at {math.degrees(sweep.bank_limit_rad):.0f}° bank)"
    )
    data = _png(fig)
    plt.close(fig)
    return data


def _plot_identify(name, identified) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    for ax, s, unit, scale in zip(
        axes, (identified.roll, identified.flight_path, identified.airspeed), ("deg", "deg", "m/s"), (180 / math.pi, 180 / math.pi, 1.0)
    ):
        ax.plot(s.t_s, s.response * scale, color="tab:blue", label="JSBSim + autopilot")
        ax.plot(s.t_s, s.first_order(s.tau_s) * scale, "--", color="tab:orange", label=f"first order, τ = {s.tau_s:.2f} s")
        ax.axhline(s.commanded * scale, color="grey", lw=0.8, ls=":", label="command")
        ax.set(xlabel="time [s]", ylabel=f"{s.quantity.replace('_', ' ')} [{unit}]", title=f"{s.quantity.replace('_', ' ')} step (fit RMS {100 * s.fit_rms:.1f} % of step)")
        ax.legend(fontsize=8)
    fig.suptitle(f"{name}: autopilot step responses and identified time constants")
    data = _png(fig)
    plt.close(fig)
    return data
