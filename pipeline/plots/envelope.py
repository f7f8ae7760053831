"""Figures of ``flightworthy envelope``: the trim sweep (envelope.png) and the identified time constants (identify.png)."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from pipeline.plots.terrain import figure_png_bytes


def envelope_png(name, sweep, speeds, level, gammas, climb) -> bytes:
    """Level-flight trim throttle against airspeed, and climb/descent trim throttle against flight-path angle."""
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
    return figure_png_bytes(fig)


def identify_png(name, identified) -> bytes:
    """The autopilot's step responses beside their first-order fits."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    for ax, s, unit, scale in zip(
        axes, (identified.roll, identified.flight_path, identified.airspeed), ("deg", "deg", "m/s"), (180 / math.pi, 180 / math.pi, 1.0)
    ):
        ax.plot(s.t_s, s.response * scale, color="tab:blue", label="JSBSim + autopilot")
        ax.plot(s.t_s, s.first_order(s.tau_s) * scale, "--", color="tab:orange", label=f"first order, τ = {s.tau_s:.2f} s")
        ax.axhline(s.commanded * scale, color="grey", lw=0.8, ls=":", label="command")
        quantity = s.quantity.replace("_", " ")
        ax.set(xlabel="time [s]", ylabel=f"{quantity} [{unit}]", title=f"{quantity} step (fit RMS {100 * s.fit_rms:.1f} % of step)")
        ax.legend(fontsize=8)
    fig.suptitle(f"{name}: autopilot step responses and identified time constants")
    return figure_png_bytes(fig)
