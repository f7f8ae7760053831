"""The figure of a scenario's batch report: all planned paths and flown trajectories over the terrain.

Top view (the job pages' hillshaded terrain, contours) and an altitude profile along the track,
one colour per planner; planned paths dashed, flown trajectories solid; each job's verdict as a
marker shape on its track (circle FLYABLE, cross NOT_FLYABLE, square ERROR), start (a flag) and goal
in the legend, the flights' sustained violations in their kind's colour, the wind as an arrow, the
map's edge when a track leaves it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.lines import Line2D

from pipeline.config.scenario import Scenario
from pipeline.flyability.kinds import kind as kind_of
from pipeline.flyability.kinds import kind_names
from pipeline.flyability.verdict import ERROR, VERDICT_MARKERS
from pipeline.plots.report import PAGE_DPI, PAGE_WIDTH_IN, TOP_VIEW_RESOLUTION
from pipeline.plots.reuse import Skeleton, agg_figure, show_colour_scale, skeleton
from pipeline.plots.terrain import GOAL_STYLE, START_STYLE, draw_top_view, draw_wind_arrow, figure_png_bytes, mark_endpoints


@dataclass(frozen=True)
class JobTracks:
    """What one job left on disk for the figure (``None`` where a file is missing).

    ``violations`` are the flight's sustained violations as ``(kind, (n, 3) positions)``.
    """

    planner: str
    verdict: str
    label: str
    planned_m: np.ndarray | None  # (n, 3)
    flown_m: np.ndarray | None  # (m, 3)
    violations: tuple[tuple[str, np.ndarray], ...] = ()


def read_planned(job_dir: Path) -> np.ndarray | None:
    try:
        samples = json.loads((job_dir / "path.json").read_text(encoding="utf-8"))["samples_m"]
        array = np.asarray(samples, dtype=float).reshape(-1, 3)
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return array if len(array) else None


def _read_flight_columns(job_dir: Path) -> np.ndarray | None:
    """t, x, y, z of flight.csv (numeric cells only, as the flight log writes them), or None.

    numpy's C reader: the csv module's rows of dicts were a sixth of a scenario page's CPU."""
    try:
        header, *lines = [line for line in (job_dir / "flight.csv").read_text(encoding="utf-8").splitlines()
                          if not line.startswith("#")]  # the log's record line
        names = header.strip().split(",")
        columns = [names.index(name) for name in ("t_s", "x_m", "y_m", "z_m")]
        rows = [line for line in lines if line.strip()]
        if not rows:
            return None
        return np.loadtxt(rows, delimiter=",", usecols=columns, ndmin=2)
    except (OSError, ValueError, TypeError):  # unreadable, a column missing, a cell not a number
        return None


def _decimate(array: np.ndarray, max_points: int) -> np.ndarray:
    step = max(1, len(array) // max_points)
    return np.vstack([array[::step], array[-1:]])


def read_flown(job_dir: Path, max_points: int = 2000) -> np.ndarray | None:
    """x, y, z of flight.csv, decimated to at most ``max_points`` rows for plotting."""
    columns = _read_flight_columns(job_dir)
    return None if columns is None else _decimate(columns[:, 1:], max_points)


def read_job_tracks(job_dir: Path, *, planner: str, verdict: str, label: str, max_points: int = 2000,
                    flight_dir: Path | None = None) -> JobTracks:
    """A job's planned path, decimated flight and the flight's sustained violations (from report.json).

    ``flight_dir`` holds the flight shown and its report (default: the job's folder; a plan flown N
    times: its worst flight's folder)."""
    flight_dir = job_dir if flight_dir is None else flight_dir
    columns = _read_flight_columns(flight_dir)
    violations = []
    if columns is not None:
        try:
            records = json.loads((flight_dir / "report.json").read_text(encoding="utf-8"))["violations"]["flown"]
        except (OSError, ValueError, KeyError, TypeError):
            records = []
        for record in records:
            if not record.get("sustained") and not record.get("terrain_strike"):
                continue
            inside = (columns[:, 0] >= record["t_start_s"]) & (columns[:, 0] <= record["t_end_s"])
            if inside.any():
                violations.append((str(record["kind"]), columns[inside, 1:]))
    flown = None if columns is None else _decimate(columns[:, 1:], max_points)
    return JobTracks(planner=planner, verdict=verdict, label=label, planned_m=read_planned(job_dir), flown_m=flown,
                     violations=tuple(violations))


def _planner_colours(planners: list[str]) -> dict[str, tuple]:
    cmap = plt.get_cmap("tab10")
    return {name: cmap(i % 10) for i, name in enumerate(planners)}


def leaves_map(track: JobTracks, x_bounds, y_bounds) -> bool:
    """Whether the job's planned path or flight goes outside the map."""
    (x0, x1), (y0, y1) = x_bounds, y_bounds
    for points in (track.planned_m, track.flown_m):
        if points is not None and ((points[:, 0] < x0) | (points[:, 0] > x1) | (points[:, 1] < y0) | (points[:, 1] > y1)).any():
            return True
    return False


def _view_bounds(tracks: list[JobTracks], x_bounds, y_bounds) -> tuple[tuple[float, float], tuple[float, float]]:
    """The map, widened (with a 3 % margin) to show tracks that leave it."""
    points = [p[:, :2] for t in tracks for p in (t.planned_m, t.flown_m) if p is not None]
    if not points:
        return x_bounds, y_bounds
    xy = np.vstack(points)
    (x0, x1), (y0, y1) = x_bounds, y_bounds
    lo_x, hi_x = min(x0, xy[:, 0].min()), max(x1, xy[:, 0].max())
    lo_y, hi_y = min(y0, xy[:, 1].min()), max(y1, xy[:, 1].max())
    if (lo_x, hi_x, lo_y, hi_y) == (x0, x1, y0, y1):
        return x_bounds, y_bounds
    pad = 0.03 * max(hi_x - lo_x, hi_y - lo_y)
    return (lo_x - pad, hi_x + pad), (lo_y - pad, hi_y + pad)


def _along_track_km(points_m: np.ndarray) -> np.ndarray:
    steps = np.linalg.norm(np.diff(points_m[:, :2], axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)]) / 1000.0


def _verdict_point(points: np.ndarray, index: int, count: int) -> np.ndarray:
    """Where a job's verdict marker sits: a staggered fraction of the way along its track (25-75 %),
    so that the markers of jobs that all reach the goal do not pile up there."""
    fraction = 0.5 if count == 1 else 0.25 + 0.5 * index / (count - 1)
    distance = _along_track_km(points)
    return points[int(np.searchsorted(distance, fraction * distance[-1]).clip(0, len(points) - 1))]


def _scenario_skeleton() -> Skeleton:
    fig = agg_figure(PAGE_WIDTH_IN, 4.9)
    top = fig.add_axes((0.07, 0.1, 0.34, 0.72))
    bar = fig.add_axes((0.435, 0.16, 0.01, 0.6))  # clear of the top view's last x tick label
    side = fig.add_axes((0.58, 0.1, 0.405, 0.66))
    colorbar = fig.colorbar(ScalarMappable(norm=Normalize(0.0, 1.0)), cax=bar, label="terrain height (m)")
    return Skeleton(fig, (top, bar, side), (top, side), colorbar)


def scenario_figure(scenario: Scenario, tracks: list[JobTracks], *, wind=None, dpi: int = PAGE_DPI, reuse: bool = True) -> bytes:
    """The scenario's terrain with every job's paths, as PNG bytes (the page embeds them): :func:`draw_scenario_figure`."""
    return figure_png_bytes(draw_scenario_figure(scenario, tracks, wind=wind, reuse=reuse), dpi=dpi, palette=True)


def draw_scenario_figure(scenario: Scenario, tracks: list[JobTracks], *, wind=None, reuse: bool = True):
    """The scenario's terrain with every job's paths: the figure.

    Colour = planner; planned dashed, flown solid; the verdict as the marker's shape; start (a flag)
    and goal in the legend; the flights' sustained violations as thick segments in the kind's colour;
    ``wind`` as ``(speed_mps, from_rad, turbulence)`` draws an arrow; tracks that leave the map widen
    the view and the map's edge is drawn. ``reuse``: on the axes of the process's previous scenario
    figure (:mod:`pipeline.plots.reuse`), the same picture as on new ones.
    """
    terrain = scenario.terrain
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    planners = sorted({t.planner for t in tracks})
    colours = _planner_colours(planners)

    sk = skeleton("scenario overview", _scenario_skeleton, reuse=reuse)
    fig, (top, _, side) = sk.figure, sk.axes
    mappable = draw_top_view(top, terrain, resolution=TOP_VIEW_RESOLUTION, contour_labels=False)
    show_colour_scale(sk.colorbar, mappable)
    kinds_seen = []
    for track in tracks:
        for kind, points in track.violations:
            top.plot(points[:, 0], points[:, 1], color=kind_of(kind).colour, lw=8, alpha=0.75, solid_capstyle="round")
            kinds_seen.append(kind)
    for index, track in enumerate(tracks):
        colour = colours[track.planner]
        if track.planned_m is not None:
            top.plot(track.planned_m[:, 0], track.planned_m[:, 1], "--", color=colour, lw=1.0, alpha=0.9)
        if track.flown_m is not None:
            top.plot(track.flown_m[:, 0], track.flown_m[:, 1], "-", color=colour, lw=1.6)
        along = track.flown_m if track.flown_m is not None else track.planned_m
        if along is not None and len(along) > 1:
            marker = VERDICT_MARKERS.get(track.verdict, VERDICT_MARKERS[ERROR])[0]
            x, y, _ = _verdict_point(along, index, len(tracks))
            top.plot(x, y, marker, color=colour, mec="black", mew=1.0, ms=9, zorder=5)
    mark_endpoints(top, scenario.start_m, scenario.goal_m)
    (vx0, vx1), (vy0, vy1) = _view_bounds(tracks, (x0, x1), (y0, y1))
    outside = sum(leaves_map(t, (x0, x1), (y0, y1)) for t in tracks)
    if (vx0, vx1, vy0, vy1) != (x0, x1, y0, y1):
        top.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="k", lw=1.2, ls=":"))
    top.set(xlim=(vx0, vx1), ylim=(vy0, vy1))
    top.set_title("top view" + (f": {outside} of {len(tracks)} jobs leave the map (dotted edge)" if outside else ""),
                  fontsize=9, color="#8a4b00" if outside else "black", y=1.0)
    if wind is not None:
        draw_wind_arrow(top, *wind)

    for track in tracks:
        colour = colours[track.planner]
        for points, style, width in ((track.planned_m, "--", 1.0), (track.flown_m, "-", 1.6)):
            if points is not None:
                side.plot(_along_track_km(points), points[:, 2], style, color=colour, lw=width)
        reference = track.flown_m if track.flown_m is not None else track.planned_m
        if reference is not None:
            ground = terrain.height(reference[:, 0], reference[:, 1])
            side.fill_between(_along_track_km(reference), ground, color="#8c6d46", alpha=0.12, lw=0)
            side.plot(_along_track_km(reference), ground, color=colour, lw=0.6, alpha=0.6)
    side.set(xlabel="horizontal distance along the track (km)", ylabel="altitude (m)")
    top.locator_params(nbins=5)  # each tick is an object to create: fewer draw faster
    side.grid(alpha=0.3)

    handles = [Line2D([], [], color=colours[p], lw=2, label=p) for p in planners]
    handles += [Line2D([], [], color="k", ls="--", lw=1, label="planned"), Line2D([], [], color="k", ls="-", lw=1.6, label="flown")]
    handles += [Line2D([], [], ls="", **style) for style in (START_STYLE, GOAL_STYLE)]
    handles += [Line2D([], [], ls="", marker=m, color="lightgrey", mec="black", ms=8, label=v) for v, (m, _) in VERDICT_MARKERS.items()]
    handles += [Line2D([], [], color=kind_of(k).colour, lw=5, alpha=0.75, label=f"{kind_of(k).label} violation")
                for k in kind_names() if k in kinds_seen]
    fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.01, 0.995), ncol=(len(handles) + 1) // 2, fontsize=8,
               frameon=False)
    side.text(0.0, 1.01, "altitude profiles (thin lines, shaded: terrain under each track)", transform=side.transAxes,
              fontsize=8, va="bottom")
    return fig
