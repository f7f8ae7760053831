"""The figure of a plan's N flights (pipeline/plots/monte_carlo.py): thinned tracks, a page-width palette PNG."""

from __future__ import annotations

import io

import numpy as np
from PIL import Image

from pipeline.flyability.verdict import FLYABLE, NOT_FLYABLE
from pipeline.plots.monte_carlo import MAX_POINTS, FlownTrack, monte_carlo_figure, thin


def _flight(seed: int, rows: int = 1500) -> np.ndarray:
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, rows)[:, None]
    return np.array([[100.0, 100.0, 150.0]]) + s * np.array([[800.0, 800.0, 20.0]]) + rng.normal(0.0, 3.0, (rows, 3)).cumsum(0) / 20


def test_thin_keeps_the_ends_and_at_most_about_max_points():
    track = _flight(0)
    thinned = thin(track)
    assert len(thinned) <= MAX_POINTS + 1 and (thinned[0] == track[0]).all() and (thinned[-1] == track[-1]).all()
    assert thin(track[:10]) is not None and len(thin(track[:10])) == 10
    assert thin(None) is None and thin(np.empty((0, 3))) is None


def test_the_figure_is_a_page_width_palette_png_and_a_flight_that_never_started_is_left_out():
    from pipeline.config.scenario import load_scenario

    scenario = load_scenario("open_plains")
    planned = _flight(99, rows=200)
    tracks = [FlownTrack(k, FLYABLE if k % 3 else NOT_FLYABLE, thin(_flight(k))) for k in range(6)] + [FlownTrack(6, NOT_FLYABLE, None)]
    png = monte_carlo_figure(scenario.terrain, planned, tracks, worst_index=3, start_m=planned[0], goal_m=planned[-1],
                             wind=(6.0, np.radians(270.0), "moderate"), title="7 flights")
    image = Image.open(io.BytesIO(png))
    assert image.mode == "P" and image.width == 1100 and len(png) < 200_000
    assert png != monte_carlo_figure(scenario.terrain, planned, tracks[:2], worst_index=None)



def test_a_flight_that_leaves_the_map_widens_the_plan_view_and_draws_the_maps_edge():
    from pipeline.config.scenario import load_scenario
    from pipeline.plots.monte_carlo import _show_all
    from pipeline.plots.reuse import agg_figure

    terrain = load_scenario("open_plains").terrain
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    inside, away = _flight(0), _flight(1) + np.array([0.0, 1500.0, 0.0])
    assert away[:, 1].max() > y1
    for tracks, widened in (([inside], False), ([inside, away], True)):
        ax = agg_figure(4.0, 4.0).add_subplot()
        ax.set(xlim=(x0, x1), ylim=(y0, y1))
        _show_all(ax, terrain, tracks)
        assert (ax.get_ylim()[1] > away[:, 1].max()) == widened and (len(ax.patches) == 1) == widened
        assert ax.get_xlim()[0] <= x0 and ax.get_ylim()[0] <= y0
