"""``flight.png``: the flown trajectory against the plan.

Three panels: top view over the hillshaded terrain (planned and flown paths), altitude against
arc length along the plan (planned path, flown altitude and the terrain under both), and the
lateral and vertical cross-track errors against time.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from flightworthy.protocols import Terrain
from pipeline.io import write_bytes_atomic
from pipeline.plots.terrain import draw_top_view, figure_png_bytes
from planners.geometry import cumulative_arc_length


def flight_figure(outcome, terrain: Terrain):
    """The figure of one :class:`pipeline.flying.FlightResult`."""
    c = outcome.log.columns
    t = outcome.tracking
    planned = outcome.path_samples_m
    fig = plt.figure(figsize=(13.0, 8.0), constrained_layout=True)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.15, 1.0))
    ax_top = fig.add_subplot(grid[:, 0])
    ax_alt = fig.add_subplot(grid[0, 1])
    ax_err = fig.add_subplot(grid[1, 1])

    mappable = draw_top_view(ax_top, terrain, start_m=planned[0], goal_m=planned[-1])
    ax_top.plot(planned[:, 0], planned[:, 1], color="white", lw=3.0, alpha=0.9)
    ax_top.plot(planned[:, 0], planned[:, 1], color="tab:blue", lw=1.6, label="planned path")
    ax_top.plot(c["x_m"], c["y_m"], color="tab:red", lw=1.2, ls="--", label="flown")
    ax_top.legend(loc="upper left", fontsize=8, framealpha=0.9)
    fig.colorbar(mappable, ax=ax_top, shrink=0.7, label="terrain height (m)")
    ax_top.set_title("top view")

    s_plan = cumulative_arc_length(planned)
    terrain_plan = terrain.height(planned[:, 0], planned[:, 1])
    ax_alt.fill_between(s_plan, np.minimum(terrain_plan.min(), 0.0), terrain_plan, color="0.8",
                        label="terrain under the plan")
    ax_alt.plot(s_plan, planned[:, 2], color="tab:blue", lw=1.6, label="planned altitude")
    if len(c["t_s"]):
        ax_alt.plot(c["arc_length_m"], c["terrain_m"], color="0.35", lw=0.8, label="terrain under the aircraft")
        ax_alt.plot(c["arc_length_m"], c["z_m"], color="tab:red", lw=1.2, ls="--", label="flown altitude")
    ax_alt.set_xlabel("arc length along the plan (m)")
    ax_alt.set_ylabel("altitude (m)")
    ax_alt.set_title("altitude profile")
    ax_alt.legend(fontsize=8, loc="best")
    ax_alt.grid(alpha=0.3)

    if len(c["t_s"]):
        ax_err.plot(c["t_s"], c["lateral_cross_track_m"], color="tab:purple", lw=1.0, label="lateral (+ left)")
        ax_err.plot(c["t_s"], c["vertical_cross_track_m"], color="tab:orange", lw=1.0, label="vertical (+ up)")
        fell_back = c["fallback"] > 0
        if np.any(fell_back):
            ax_err.plot(c["t_s"][fell_back], np.zeros(int(fell_back.sum())), "k|", ms=8, label="fallback active")
    ax_err.axhline(0.0, color="black", lw=0.5)
    ax_err.set_xlabel("time (s)")
    ax_err.set_ylabel("cross-track error (m)")
    ax_err.set_title(
        f"cross-track RMS {t['cross_track_rms_m']:.2f} m (lateral {t['lateral_cross_track_rms_m']:.2f}, "
        f"vertical {t['vertical_cross_track_rms_m']:.2f}), max {t['cross_track_max_m']:.2f} m", fontsize=10)
    ax_err.legend(fontsize=8, loc="best")
    ax_err.grid(alpha=0.3)

    wind = (f"wind {outcome.wind_speed_mps:.1f} m/s from {math.degrees(outcome.wind_from_rad) % 360:.0f} deg, "
            f"turbulence {outcome.turbulence}")
    fig.suptitle(f"{outcome.scenario}: {outcome.aircraft} flown by {outcome.controller} on {outcome.plant} "
                 f"({wind}; end: {t['termination']})", fontsize=11)
    return fig


def write_flight_png(path: str | Path, outcome, terrain: Terrain) -> Path:
    """Write ``flight.png`` atomically."""
    return write_bytes_atomic(path, figure_png_bytes(flight_figure(outcome, terrain)))
