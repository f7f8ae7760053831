"""Figures reused across the reports one process draws: the skeleton built once, the data redrawn.

A batch worker draws the same four report figures for every job (and a batch the same scenario
figure for every scenario). Building a figure's axes and their tick objects was about 30 % of a
report's CPU (docs/performance.md, "Jobs and reports"), and none of it depends on the job: :func:`skeleton` builds a figure's :class:`Skeleton` (figure, axes,
colour bar) on its first use in a thread and, on later uses, hands the same one back with every
data artist removed (lines, collections, patches, images, texts, legends) and the axes' data
limits, autoscaling and scales reset, so that what is drawn next gives the same picture as on a
fresh figure. Axes settings a figure function changes per job (limits, locators, titles) it sets
on every call.

Figures are plain :class:`matplotlib.figure.Figure` objects on an Agg canvas, not registered
with pyplot: closing them is not needed and nothing else in the process sees them.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

_LOCAL = threading.local()  # one set of skeletons per thread: a figure is never drawn by two at once


@dataclass(frozen=True)
class Skeleton:
    """A figure and its axes; ``data_axes`` are those cleared between uses (not a colour bar's)."""

    figure: Figure
    axes: tuple
    data_axes: tuple
    colorbar: Any = None


def agg_figure(width_in: float, height_in: float) -> Figure:
    """A figure on its own Agg canvas, outside pyplot's figure manager."""
    figure = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(figure)
    return figure


def skeleton(key: str, build: Callable[[], Skeleton], *, reuse: bool = True) -> Skeleton:
    """The skeleton of figure ``key``: ``build()``'s on first use in this thread (or with
    ``reuse=False``), else the one built before, cleared of its data (:func:`clear_data`)."""
    if not reuse:
        return build()
    cache = _LOCAL.__dict__.setdefault("skeletons", {})
    found = cache.get(key)
    if found is None:
        found = cache[key] = build()
    else:
        clear_data(found)
    return found


def show_colour_scale(colorbar, mappable) -> None:
    """Show ``mappable``'s colours and range on a skeleton's colour bar (built on a mappable of its own)."""
    if colorbar.mappable.get_cmap() != mappable.get_cmap():  # each change redraws the bar
        colorbar.mappable.set_cmap(mappable.get_cmap())
    colorbar.mappable.set_clim(*mappable.get_clim())


def forget_skeletons() -> None:
    """Drop this thread's skeletons (the next figures are built fresh)."""
    _LOCAL.__dict__.pop("skeletons", None)


def clear_data(sk: Skeleton) -> None:
    """Remove what the last figure drew on ``sk``: its data artists, legends and suptitle, and reset
    the data axes' data limits, autoscaling and (2-D) scales to a fresh axes' state."""
    figure = sk.figure
    for legend in list(figure.legends):
        legend.remove()
    if figure.get_suptitle():
        figure.suptitle("")
    for ax in sk.data_axes:
        for artist in (*ax.lines, *ax.collections, *ax.patches, *ax.images, *ax.texts, *ax.artists):
            artist.remove()
        if ax.get_legend() is not None:
            ax.get_legend().remove()
        if ax.name != "3d":
            for get_scale, set_scale in ((ax.get_xscale, ax.set_xscale), (ax.get_yscale, ax.set_yscale)):
                if get_scale() != "linear":
                    set_scale("linear")
        ax.relim()  # no artist left: empty data limits, the next artists set them
        ax.set_autoscale_on(True)
