"""``path.png``: a planned path over the terrain, top view and 3-D, reusing :mod:`pipeline.plots.terrain`."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from flightworthy.protocols import Terrain
from pipeline.io import write_bytes_atomic
from pipeline.plots.terrain import Z_LABEL_ROOM, draw_surface, draw_top_view, figure_png_bytes

PATH_STYLE = {"color": "tab:blue", "linewidth": 2.2, "label": "planned path"}
WAYPOINT_STYLE = {"marker": "s", "color": "white", "markeredgecolor": "tab:blue", "markersize": 6, "linestyle": "none", "label": "inner waypoints"}


def path_figure(terrain: Terrain, samples_m, waypoints_m, *, ceiling_m=None, title: str = "", subtitle: str = ""):
    """Top view (left, colorbar) and 3-D view (right) of the path ``samples_m`` (n, 3) with its waypoints."""
    samples = np.asarray(samples_m, dtype=float)
    waypoints = np.asarray(waypoints_m, dtype=float)
    start, goal, inner = waypoints[0], waypoints[-1], waypoints[1:-1]
    fig = plt.figure(figsize=(13, 5.8), layout="constrained")
    fig.get_layout_engine().set(rect=Z_LABEL_ROOM)
    ax_top = fig.add_subplot(1, 2, 1)
    ax_3d = fig.add_subplot(1, 2, 2, projection="3d")

    mappable = draw_top_view(ax_top, terrain, start_m=start, goal_m=goal)
    ax_top.plot(samples[:, 0], samples[:, 1], **PATH_STYLE)
    ax_top.plot(inner[:, 0], inner[:, 1], **WAYPOINT_STYLE)
    _include(ax_top, samples)
    fig.colorbar(mappable, ax=ax_top, label="terrain height (m)", shrink=0.85)
    ax_top.legend(loc="upper left", fontsize=8, framealpha=0.85)
    ax_top.set_title("top view" + (f" -- {subtitle}" if subtitle else ""), fontsize=10)

    draw_surface(ax_3d, terrain, ceiling_m=ceiling_m, start_m=start, goal_m=goal)
    ax_3d.plot(samples[:, 0], samples[:, 1], samples[:, 2], **PATH_STYLE)
    ax_3d.plot(inner[:, 0], inner[:, 1], inner[:, 2], **WAYPOINT_STYLE)
    ground = terrain.height(inner[:, 0], inner[:, 1])
    for (x, y, z), g in zip(inner, ground):  # stems show each waypoint's height above the ground
        ax_3d.plot([x, x], [y, y], [g, z], color="tab:blue", linestyle=":", linewidth=1.0)
    ax_3d.set_title("3-D view (dotted: waypoint height above ground)", fontsize=10)
    ax_3d.legend(loc="upper left", fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def _include(ax, samples: np.ndarray) -> None:
    """Widen the top view when the spline overshoots the map, so the whole path shows."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    margin = 0.02 * max(x1 - x0, y1 - y0)
    lo, hi = samples[:, :2].min(axis=0), samples[:, :2].max(axis=0)
    if lo[0] < x0 or hi[0] > x1 or lo[1] < y0 or hi[1] > y1:
        ax.set_xlim(min(x0, lo[0] - margin), max(x1, hi[0] + margin))
        ax.set_ylim(min(y0, lo[1] - margin), max(y1, hi[1] + margin))
        ax.set_facecolor("0.92")  # outside the map


def write_path_png(file: str | Path, terrain: Terrain, samples_m, waypoints_m, **kwargs) -> Path:
    """Write :func:`path_figure` to ``file`` atomically; returns the path."""
    return write_bytes_atomic(file, figure_png_bytes(path_figure(terrain, samples_m, waypoints_m, **kwargs)))
