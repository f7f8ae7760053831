"""The figure of a scenario's batch report: all planned paths and flown trajectories over the terrain.

Top view (terrain shaded, contours) and an altitude profile along the track, one colour per
planner; planned paths dashed, flown trajectories solid; the end of each flight marked with its
verdict (circle FLYABLE, cross NOT_FLYABLE, square ERROR).
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from pipeline.flyability.verdict import ERROR, VERDICT_MARKERS


@dataclass(frozen=True)
class JobTracks:
    """What one job left on disk for the figure (``None`` where a file is missing)."""

    planner: str
    verdict: str
    label: str
    planned_m: np.ndarray | None  # (n, 3)
    flown_m: np.ndarray | None  # (m, 3)


def read_planned(job_dir: Path) -> np.ndarray | None:
    try:
        samples = json.loads((job_dir / "path.json").read_text(encoding="utf-8"))["samples_m"]
        array = np.asarray(samples, dtype=float).reshape(-1, 3)
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return array if len(array) else None


def read_flown(job_dir: Path, max_points: int = 2000) -> np.ndarray | None:
    """x, y, z of flight.csv, decimated to at most ``max_points`` rows for plotting."""
    try:
        text = (job_dir / "flight.csv").read_text(encoding="utf-8")
        reader = csv.DictReader(io.StringIO(text))
        rows = [(float(r["x_m"]), float(r["y_m"]), float(r["z_m"])) for r in reader]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not rows:
        return None
    array = np.asarray(rows)
    step = max(1, len(array) // max_points)
    return np.vstack([array[::step], array[-1:]])


def _planner_colours(planners: list[str]) -> dict[str, tuple]:
    cmap = plt.get_cmap("tab10")
    return {name: cmap(i % 10) for i, name in enumerate(planners)}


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


def scenario_figure(scenario, tracks: list[JobTracks], path: Path) -> Path:
    """Draw the scenario's terrain with every job's paths and write a PNG to ``path``."""
    terrain = scenario.terrain
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    xs = np.linspace(x0, x1, 200)
    ys = np.linspace(y0, y1, 200)
    grid_x, grid_y = np.meshgrid(xs, ys)
    heights = np.asarray(terrain.height(grid_x, grid_y), dtype=float)
    planners = sorted({t.planner for t in tracks})
    colours = _planner_colours(planners)

    fig, (top, side) = plt.subplots(1, 2, figsize=(14, 6.2), gridspec_kw={"width_ratios": [1.0, 1.25]})
    shade = top.pcolormesh(xs, ys, heights, cmap="terrain", shading="auto", vmin=min(0.0, heights.min()))
    top.contour(xs, ys, heights, levels=10, colors="k", linewidths=0.4, alpha=0.5)
    fig.colorbar(shade, ax=top, label="terrain height (m)", shrink=0.85)
    for track in tracks:
        colour = colours[track.planner]
        if track.planned_m is not None:
            top.plot(track.planned_m[:, 0], track.planned_m[:, 1], "--", color=colour, lw=1.0, alpha=0.9)
        if track.flown_m is not None:
            top.plot(track.flown_m[:, 0], track.flown_m[:, 1], "-", color=colour, lw=1.6)
        end = track.flown_m if track.flown_m is not None else track.planned_m
        marker, edge = VERDICT_MARKERS.get(track.verdict, VERDICT_MARKERS[ERROR])
        if end is not None:
            top.plot(end[-1, 0], end[-1, 1], marker, color=colour, mec=edge, mew=2.0, ms=9)
    start, goal = scenario.start_m, scenario.goal_m
    top.plot(start[0], start[1], "^", color="white", mec="k", ms=11, label="start")
    top.plot(goal[0], goal[1], "*", color="gold", mec="k", ms=15, label="goal")
    (vx0, vx1), (vy0, vy1) = _view_bounds(tracks, (x0, x1), (y0, y1))
    if (vx0, vx1, vy0, vy1) != (x0, x1, y0, y1):
        top.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="k", lw=1.2, ls=":", label="map edge"))
    top.set(xlim=(vx0, vx1), ylim=(vy0, vy1), xlabel="x east (m)", ylabel="y north (m)", title="top view")
    top.set_aspect("equal")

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
    side.set(xlabel="horizontal distance along the track (km)", ylabel="altitude (m)", title="altitude profiles (thin lines, shaded: terrain under each track)")
    side.grid(alpha=0.3)

    handles = [Line2D([], [], color=colours[p], lw=2, label=p) for p in planners]
    handles += [
        Line2D([], [], color="k", ls="--", lw=1, label="planned"),
        Line2D([], [], color="k", ls="-", lw=1.6, label="flown"),
    ]
    handles += [Line2D([], [], ls="", marker=m, color="w", mec=c, mew=2, ms=9, label=v) for v, (m, c) in VERDICT_MARKERS.items()]
    side.legend(handles=handles, loc="best", fontsize=8, framealpha=0.85)
    fig.suptitle(f"scenario {scenario.name}: {len(tracks)} jobs, colour = planner")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    from pipeline.io import write_bytes_atomic  # noqa: PLC0415

    write_bytes_atomic(path, buffer.getvalue())
    return path
