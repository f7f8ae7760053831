"""The figure of N flights of one plan in turbulence: every flown track over the terrain, coloured by its verdict.

Plan view (the report pages' hillshaded terrain) and altitude profile (altitude against the
horizontal distance flown, the terrain under the plan shaded); the plan dashed, each flight a thin
line in its verdict's colour (green FLYABLE, red NOT_FLYABLE), the worst flight thick on top, the
wind as an arrow; flights that leave the map widen the plan view. Many tracks are drawn as one line collection per verdict, each track thinned to
at most :data:`MAX_POINTS` points, so a thousand flights draw as fast as a few.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from flightworthy.protocols import Terrain
from pipeline.flyability.verdict import ERROR, FLYABLE, NOT_FLYABLE, VERDICT_COLOURS
from pipeline.plots.report import PAGE_DPI, PAGE_WIDTH_IN, TOP_VIEW_RESOLUTION
from pipeline.plots.reuse import agg_figure, show_colour_scale
from pipeline.plots.terrain import draw_top_view, draw_wind_arrow, figure_png_bytes

MAX_POINTS = 400  # per track: a 2-3 km flight at about one point per 5-8 m, finer than a line's width on the page


@dataclass(frozen=True)
class FlownTrack:
    """One flight of the plan for the figure: its index, verdict and (m, 3) positions (None: it never started)."""

    index: int
    verdict: str
    position_m: np.ndarray | None


def thin(position_m: np.ndarray | None, max_points: int = MAX_POINTS) -> np.ndarray | None:
    """Every k-th row and the last: at most ``max_points + 1`` rows (None and empty give None)."""
    if position_m is None or len(position_m) == 0:
        return None
    points = np.asarray(position_m, dtype=float)[:, :3]
    step = max(1, -(-len(points) // max_points))  # ceil
    return points if step == 1 else np.vstack([points[::step], points[-1:]])


def _along_m(points_m: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points_m[:, :2], axis=0), axis=1))])


def _segments(tracks: Sequence[FlownTrack], profile: bool) -> list[np.ndarray]:
    if profile:
        return [np.column_stack([_along_m(t.position_m) / 1000.0, t.position_m[:, 2]]) for t in tracks]
    return [t.position_m[:, :2] for t in tracks]


def _line_width(count: int) -> float:
    return float(np.clip(2.0 / np.sqrt(max(count, 1)), 0.4, 1.2))


def _show_all(ax, terrain: Terrain, tracks: Sequence[np.ndarray]) -> None:
    """Widen the plan view (3 % margin) to flights that leave the map, and draw the map's edge dotted then."""
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    xy = np.vstack([t[:, :2] for t in tracks])
    low, high = xy.min(axis=0), xy.max(axis=0)
    if low[0] >= x0 and low[1] >= y0 and high[0] <= x1 and high[1] <= y1:
        return
    lo_x, lo_y, hi_x, hi_y = min(x0, low[0]), min(y0, low[1]), max(x1, high[0]), max(y1, high[1])
    pad = 0.03 * max(hi_x - lo_x, hi_y - lo_y)
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="k", lw=1.2, ls=":"))
    ax.set(xlim=(lo_x - pad, hi_x + pad), ylim=(lo_y - pad, hi_y + pad))


def monte_carlo_figure(terrain: Terrain, planned_m: np.ndarray, tracks: Sequence[FlownTrack], *, worst_index: int | None,
                       start_m=None, goal_m=None, wind=None, title: str = "", dpi: int = PAGE_DPI) -> bytes:
    """The N flights over the terrain as PNG bytes (see the module docstring).

    ``wind`` is ``(speed_mps, from_rad, turbulence)`` or None; ``worst_index`` the flight drawn thick.
    """
    fig = agg_figure(PAGE_WIDTH_IN, 4.9)
    top = fig.add_axes((0.07, 0.1, 0.34, 0.72))
    bar = fig.add_axes((0.435, 0.16, 0.01, 0.6))
    side = fig.add_axes((0.58, 0.1, 0.405, 0.66))
    colorbar = fig.colorbar(ScalarMappable(norm=Normalize(0.0, 1.0)), cax=bar, label="terrain height (m)")
    show_colour_scale(colorbar, draw_top_view(top, terrain, start_m=start_m, goal_m=goal_m, resolution=TOP_VIEW_RESOLUTION,
                                              contour_labels=False))
    planned = np.asarray(planned_m, dtype=float)
    flown = [t for t in tracks if t.position_m is not None and len(t.position_m) > 1]
    width = _line_width(len(flown))
    alpha = float(np.clip(3.0 / np.sqrt(max(len(flown), 1)), 0.25, 0.9))
    worst = next((t for t in flown if t.index == worst_index), None)
    for axes, profile in ((top, False), (side, True)):
        for verdict in (FLYABLE, ERROR, NOT_FLYABLE):  # failures drawn last, on top
            members = [t for t in flown if t.verdict == verdict]
            if members:
                axes.add_collection(LineCollection(_segments(members, profile), colors=VERDICT_COLOURS[verdict],
                                                   linewidths=width, alpha=alpha, zorder=3))
        if worst is not None:
            (line,) = _segments([worst], profile)
            axes.plot(line[:, 0], line[:, 1], color=VERDICT_COLOURS.get(worst.verdict, "black"), lw=2.4, zorder=4)
    _show_all(top, terrain, [planned, *(t.position_m for t in flown)])
    top.plot(planned[:, 0], planned[:, 1], color="white", lw=2.6, alpha=0.8, zorder=2)
    top.plot(planned[:, 0], planned[:, 1], "--", color="black", lw=1.2, zorder=5)
    top.locator_params(nbins=5)
    if wind is not None:
        draw_wind_arrow(top, *wind)

    along_km = _along_m(planned) / 1000.0
    ground = terrain.height(planned[:, 0], planned[:, 1])
    heights = np.concatenate([ground, planned[:, 2], *(t.position_m[:, 2] for t in flown)])
    floor_m = float(heights.min() - 0.05 * max(float(np.ptp(heights)), 1.0))  # the terrain's own range, not down to 0 m
    side.fill_between(along_km, floor_m, ground, color="#8c6d46", alpha=0.25, lw=0, label="terrain under the plan")
    side.plot(along_km, planned[:, 2], "--", color="black", lw=1.2, zorder=5)
    side.autoscale_view()
    side.set_ylim(bottom=floor_m)
    side.set(xlabel="horizontal distance along the track (km)", ylabel="altitude (m)")
    side.grid(alpha=0.3)

    counts = {v: sum(t.verdict == v for t in tracks) for v in (FLYABLE, NOT_FLYABLE, ERROR)}
    handles = [Line2D([], [], color="black", ls="--", lw=1.2, label="plan")]
    handles += [Line2D([], [], color=VERDICT_COLOURS[v], lw=2, label=f"{v} ({n})") for v, n in counts.items() if n]
    if worst is not None:
        handles.append(Line2D([], [], color=VERDICT_COLOURS.get(worst.verdict, "black"), lw=2.4,
                              label=f"worst flight (seed-{worst.index})"))
    handles.append(Line2D([], [], color="#8c6d46", alpha=0.5, lw=6, label="terrain under the plan"))
    fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.01, 0.995), ncol=len(handles), fontsize=8, frameon=False)
    fig.text(0.5, 0.905, title or f"{len(tracks)} flights of one plan", ha="center", va="center", fontsize=10)
    side.text(0.0, 1.01, "altitude profiles (the plan dashed)", transform=side.transAxes, fontsize=8, va="bottom")
    return figure_png_bytes(fig, dpi=dpi, palette=True)
