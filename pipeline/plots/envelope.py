"""Figures of ``flightworthy envelope``: the envelope over altitude or the trim sweep at one altitude (envelope.png),
and the identified time constants (identify.png)."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from aircraft.types import GRAVITY_MPS2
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
    b.plot(np.degrees(gammas), climb, "o-", color="tab:blue", label=f"trim at {m.flight_speed_mps:.1f} m/s")
    b.axvline(math.degrees(m.max_climb_rad), color="tab:red", ls="--", label=f"max climb {math.degrees(m.max_climb_rad):.2f}°")
    b.axvline(-math.degrees(m.max_descent_rad), color="tab:purple", ls="--", label=f"steepest descent {-math.degrees(m.max_descent_rad):.2f}°")
    b.set(xlabel="flight-path angle [deg]", ylabel="trim throttle [-]", title="climb and descent at the flight speed", ylim=(-0.05, 1.05))
    b.legend(fontsize=8)
    fig.suptitle(
        f"{name}: envelope from JSBSim trims at {m.altitude_m:.0f} m "
        f"(min turn radius {sweep.min_turn_radius_m:.0f} m at {math.degrees(sweep.bank_limit_rad):.0f}° bank)"
    )
    return figure_png_bytes(fig)


RAW = {"marker": "o", "ls": "-", "lw": 1.6, "ms": 5}  # measured points and the interpolation between them
MARGIN = {"ls": "--", "lw": 1.4}  # with the airframe's margins (what plans are judged by)


def envelope_table_png(name, sweep, table) -> bytes:
    """The envelope against altitude: flight-path angles, climb rate, speeds and turn radius, service ceiling marked.

    ``sweep`` is an :class:`aircraft.envelope_sweep.EnvelopeTableSweep`, ``table`` the
    :class:`aircraft.types.EnvelopeTable` with margins from it. Altitude runs up the vertical axis,
    as in aircraft performance charts; markers are the measured levels, lines the linear
    interpolation planners and checkers use between them. Legends sit below the panels, clear of the data.
    """
    measured = sweep.measured
    h = np.array([m.altitude_m for m in measured])
    fig, axes = plt.subplots(1, 4, figsize=(15, 6.2), sharey=True, constrained_layout=True)
    _angles_panel(axes[0], measured, table)
    _climb_rate_panel(axes[1], measured, sweep.ceiling)
    _speeds_panel(axes[2], measured, table)
    _radius_panel(axes[3], table)
    ceiling = sweep.ceiling
    top_m = ceiling.service_ceiling_m
    label = (f"search cap {top_m:.0f} m (the service ceiling is higher)" if ceiling.capped
             else f"service ceiling {top_m:.0f} m (climb {ceiling.climb_rate_mps:.3f} m/s)")
    for ax in axes:
        ax.axhline(top_m, color="black", lw=1.0, ls=(0, (6, 3)), label=label if ax is axes[0] else None)
        ax.grid(True, color="0.88", lw=0.6)
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), frameon=False)
    axes[-1].annotate(label.split(" (")[0], xy=(0.98, top_m), xycoords=("axes fraction", "data"), xytext=(0, 3),
                      textcoords="offset points", ha="right", va="bottom", fontsize=8)
    axes[0].set_ylabel("altitude above sea level [m]")
    axes[0].set_ylim(min(0.0, h[0]) - 100.0, 1.06 * max(h[-1], top_m))
    fig.suptitle(f"{name}: flight envelope against altitude from JSBSim trims "
                 f"(markers: measured levels; dashed: with the airframe's margins)", fontsize=11)
    return figure_png_bytes(fig)


def _angles_panel(ax, measured, table) -> None:
    h = [m.altitude_m for m in measured]
    ax.plot([math.degrees(m.max_climb_rad) for m in measured], h, color="tab:blue", label="max sustained climb", **RAW)
    ax.plot(np.degrees(table.max_climb_rad), table.altitude_m, color="tab:blue", **MARGIN, label="max climb, margins")
    ax.plot([-math.degrees(m.max_descent_rad) for m in measured], h, color="tab:orange", label="steepest steady descent", **RAW)
    ax.plot(-np.degrees(table.max_descent_rad), table.altitude_m, color="tab:orange", **MARGIN, label="max descent, margins")
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.set(xlabel="flight-path angle at the flight speed [deg]", title="climb (+) and descent (−) angle")


def _climb_rate_panel(ax, measured, ceiling) -> None:
    h = [m.altitude_m for m in measured]
    rate = [m.flight_speed_mps * math.sin(m.max_climb_rad) for m in measured]
    ax.plot(rate, h, color="tab:blue", label="max climb rate at the flight speed", **RAW)
    ax.axvline(ceiling.climb_rate_mps, color="tab:red", lw=1.0, ls=":", label=f"{ceiling.climb_rate_mps:.3f} m/s = 100 ft/min")
    ax.set(xlabel="max rate of climb [m/s]", title="rate of climb", xlim=(0.0, 1.1 * max(rate)))


def _speeds_panel(ax, measured, table) -> None:
    h = [m.altitude_m for m in measured]
    ax.plot(table.flight_speed_mps, table.altitude_m, color="tab:green", lw=5, alpha=0.35, solid_capstyle="butt",
            label="flight speed: max(cruise, min speed)")
    ax.plot([m.stall_speed_mps for m in measured], h, color="tab:red", label="lowest level trim (stall)", **RAW)
    ax.plot(table.min_speed_mps, table.altitude_m, color="tab:red", **MARGIN, label="min speed, margins")
    ax.plot([m.max_speed_mps for m in measured], h, color="tab:purple", label="max level speed", **RAW)
    ax.plot(table.max_speed_mps, table.altitude_m, color="tab:purple", **MARGIN, label="max speed, margins")
    ax.set(xlabel="true airspeed [m/s]", title="speeds")


def _radius_panel(ax, table) -> None:
    bank_deg = math.degrees(math.atan(float(table.flight_speed_mps[0]) ** 2 / (GRAVITY_MPS2 * float(table.min_turn_radius_m[0]))))
    ax.plot(table.min_turn_radius_m, table.altitude_m, color="tab:green", marker="o", ms=5, lw=1.6,
            label=f"min turn radius at the flight speed, {bank_deg:.0f}° bank")
    ax.set(xlabel="min turn radius [m]", title="min turn radius", xlim=(0.0, 1.15 * float(np.max(table.min_turn_radius_m))))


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
