"""Figures of the reproduction experiment: convergence, final-fitness boxplot and best paths.

* ``convergence.png`` -- per algorithm, the mean best-so-far fitness against fitness evaluations,
  with the interquartile band of the runs. Runs record their best-so-far at their own evaluation
  counts (a batch per iteration, batch sizes differ between optimizers), so every history is read
  on a common grid as a right-continuous step function: at ``e`` evaluations a run's value is the
  best it had after its last batch ending at or before ``e`` (its final best once it has ended).
  Each algorithm's curve starts after its initial population and ends at its longest run.
* ``boxplot.png`` -- final best fitness per algorithm, every run drawn over the box (dot:
  collision-free best path, cross: the best path still hits the terrain);
  log scale when the values span more than a factor of 10 (a collision penalty is >= 1000).
* ``paths.png`` -- the best run's path of each algorithm over the terrain: top view and 3-D.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from flightworthy.protocols import Terrain
from pipeline.io import write_bytes_atomic
from pipeline.plots.terrain import draw_surface, draw_top_view, figure_png_bytes
from pipeline.reproduce.experiment import ABLATION, ExperimentResult
from pipeline.reproduce.runner import best_record, display_name

COLORS = {"ipso": "tab:blue", "cpso": "tab:orange", "abc": "tab:green", "afsa": "tab:purple", "full": "tab:blue"}
# Colours of labels without a fixed one (ablation variants); no grey, which the legend uses.
EXTRA_COLORS = ("tab:brown", "tab:pink", "tab:red", "tab:olive", "tab:cyan", "tab:orange", "tab:green", "tab:purple")


def _color(label: str, index: int) -> str:
    return COLORS.get(label, EXTRA_COLORS[index % len(EXTRA_COLORS)])


def step_on_grid(history_evaluations: np.ndarray, history_best: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """A best-so-far history read on ``grid`` as a right-continuous step function.

    NaN before the run's first batch; after its last evaluation the final best is carried on.
    """
    evals = np.asarray(history_evaluations, dtype=float)
    best = np.asarray(history_best, dtype=float)
    index = np.searchsorted(evals, grid, side="right") - 1
    values = best[np.clip(index, 0, len(best) - 1)]
    return np.where(index >= 0, values, np.nan)


def convergence_bands(histories: Sequence[tuple[np.ndarray, np.ndarray]], grid: np.ndarray):
    """Mean, 25th and 75th percentiles over the runs at each grid point.

    A grid point before some run's first batch is NaN (optimizers evaluate their whole initial
    population first, so this only cuts the start of the curve).
    """
    table = np.vstack([step_on_grid(e, b, grid) for e, b in histories])
    mean = np.full(grid.shape, np.nan)
    q1 = np.full(grid.shape, np.nan)
    q3 = np.full(grid.shape, np.nan)
    full = np.all(np.isfinite(table), axis=0)
    if np.any(full):
        mean[full] = np.mean(table[:, full], axis=0)
        q1[full], q3[full] = np.percentile(table[:, full], [25.0, 75.0], axis=0)
    return mean, q1, q3


def _log_scale_wanted(values: np.ndarray) -> bool:
    values = values[np.isfinite(values)]
    return values.size > 0 and values.min() > 0 and values.max() / values.min() > 10.0


def convergence_figure(groups: Mapping[str, Sequence], *, title: str, points: int = 400):
    """Mean best fitness vs evaluations with the IQR band, one curve per algorithm."""
    fig, ax = plt.subplots(figsize=(8.5, 5.2), layout="constrained")
    all_values = []
    for index, (label, records) in enumerate(groups.items()):
        # Each algorithm's curve runs up to its own longest run (paper mode: budgets differ).
        max_evals = max(int(r.history_evaluations[-1]) for r in records)
        grid = np.unique(np.linspace(1, max_evals, points).round())
        mean, q1, q3 = convergence_bands([(r.history_evaluations, r.history_best) for r in records], grid)
        color = _color(label, index)
        ax.plot(grid, mean, color=color, linewidth=1.8, label=f"{display_name(label)} (mean of {len(records)})")
        ax.fill_between(grid, q1, q3, color=color, alpha=0.2, linewidth=0)
        all_values.append(np.concatenate([mean[np.isfinite(mean)], q1[np.isfinite(q1)]]))
    values = np.concatenate(all_values) if all_values else np.array([])
    if _log_scale_wanted(values):
        ax.set_yscale("log")
    ax.set_xlabel("fitness evaluations")
    ax.set_ylabel("best fitness so far (lower is better)")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(title="shaded: interquartile range of the runs", fontsize=9, title_fontsize=8)
    return fig


def boxplot_figure(groups: Mapping[str, Sequence], *, title: str, seed: int = 0):
    """Final best fitness of every run per algorithm: box (quartiles, 1.5 IQR whiskers) plus dots."""
    labels = list(groups)
    data = [np.array([r.fitness for r in groups[label]]) for label in labels]
    safe = [np.array([r.collision_free for r in groups[label]]) for label in labels]
    fig, ax = plt.subplots(figsize=(max(6.0, 1.5 * len(labels) + 3) + 2.5, 5.2), layout="constrained")
    box = ax.boxplot(data, patch_artist=True, widths=0.55, showfliers=False, medianprops={"color": "black"})
    jitter = np.random.default_rng(seed)  # only for the dots' horizontal spread
    for index, (patch, values) in enumerate(zip(box["boxes"], data)):
        color = _color(labels[index], index)
        patch.set_facecolor(color)
        patch.set_alpha(0.35)
        x = index + 1 + jitter.uniform(-0.18, 0.18, size=values.size)
        ok = safe[index]
        ax.plot(x[ok], values[ok], linestyle="none", marker="o", markersize=3, color=color, alpha=0.8)
        ax.plot(x[~ok], values[~ok], linestyle="none", marker="x", markersize=4, color=color, alpha=0.9)
        ax.plot([index + 1], [np.mean(values)], marker="D", color="black", markersize=5, linestyle="none", label="mean" if index == 0 else None)
    ax.set_xticks(range(1, len(labels) + 1), [f"{display_name(label)}\n(n={len(v)})" for label, v in zip(labels, data)])
    if _log_scale_wanted(np.concatenate(data)):
        ax.set_yscale("log")
    # Neutral legend entries for the run markers (their colour is the algorithm's).
    ax.plot([], [], linestyle="none", marker="o", markersize=4, color="gray", label="run, collision-free best path")
    ax.plot([], [], linestyle="none", marker="x", markersize=5, color="gray", label="run whose best path hits the terrain")
    ax.set_ylabel("final best fitness (lower is better)")
    ax.set_title(title)
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9)  # outside: never over the runs
    return fig


def paths_figure(best: Mapping[str, object], terrain: Terrain, *, start_m, goal_m, ceiling_m: float, title: str):
    """Best path of each algorithm over the terrain, top view (left) and 3-D (right)."""
    fig = plt.figure(figsize=(14, 6.2), layout="constrained")
    ax_top = fig.add_subplot(1, 2, 1)
    ax_3d = fig.add_subplot(1, 2, 2, projection="3d")
    mappable = draw_top_view(ax_top, terrain, start_m=start_m, goal_m=goal_m)
    fig.colorbar(mappable, ax=ax_top, label="terrain height (m)", shrink=0.85)
    draw_surface(ax_3d, terrain, start_m=start_m, goal_m=goal_m, ceiling_m=ceiling_m, resolution=60)
    for index, (label, record) in enumerate(best.items()):
        color = _color(label, index)
        s, w = record.samples_m, record.waypoints_m
        name = f"{display_name(label)}: F = {record.fitness:.2f}"
        ax_top.plot(s[:, 0], s[:, 1], color=color, linewidth=2.0, label=name)
        ax_top.plot(w[1:-1, 0], w[1:-1, 1], linestyle="none", marker="s", markersize=4, color=color, markeredgecolor="black")
        ax_3d.plot(s[:, 0], s[:, 1], s[:, 2], color=color, linewidth=2.2, label=name, zorder=10)
    ax_top.legend(loc="upper left", fontsize=8, framealpha=0.85)
    ax_top.set_title("top view (squares: inner waypoints)")
    ax_3d.set_title("3-D view")
    ax_3d.view_init(elev=32, azim=-120)
    fig.suptitle(title)
    return fig


def write_png(path: str | Path, fig) -> Path:
    """Write a figure atomically and close it."""
    return write_bytes_atomic(path, figure_png_bytes(fig, dpi=140))


def write_experiment_figures(out: Path, result: ExperimentResult) -> tuple[str, ...]:
    """``convergence.png``, ``boxplot.png`` and ``paths.png`` of one experiment into ``out``; returns their names."""
    scenario, groups = result.scenario, result.groups()
    subtitle = f"{scenario.name}, {result.runs} runs each, {result.budget_text}"
    write_png(out / "convergence.png", convergence_figure(groups, title=f"Convergence ({subtitle})"))
    write_png(out / "boxplot.png", boxplot_figure(groups, title=f"Final best fitness ({subtitle})"))
    best = {name: best_record(group) for name, group in groups.items()}
    what = "variant" if result.experiment == ABLATION else "algorithm"
    write_png(out / "paths.png", paths_figure(
        best, scenario.terrain, start_m=scenario.start_m, goal_m=scenario.goal_m, ceiling_m=scenario.ceiling_m,
        title=f"Best path of each {what} over {result.runs} runs ({scenario.name}, {result.budget_text})",
    ))
    return ("convergence.png", "boxplot.png", "paths.png")
