"""Every figure keeps its labels on its canvas: the drawn figure's tight bounding box (every artist: tick
labels, axis labels, titles, legends, colour bars) against the figure's own box. The report figures
(pipeline/plots/report.py), ``plan paper``'s path.png, ``export --map-png``, a batch scenario page's
figure and terrain.png, drawn from realistic inputs (tests/helpers/figure_cases.py)."""

from __future__ import annotations

import pytest

from pipeline.plots.terrain import overflow_in
from tests.helpers.figure_cases import figure_makers

PIXEL_IN = 0.01  # one pixel at the pages' 100 dpi


@pytest.mark.slow
@pytest.mark.parametrize("name", list(figure_makers()))
def test_no_label_leaves_the_canvas(name):
    fig = figure_makers()[name]()
    left, bottom, right, top = overflow_in(fig)
    assert max(left, bottom, right, top) < PIXEL_IN, (
        f"{name}: artists reach {left:.3f} / {bottom:.3f} / {right:.3f} / {top:.3f} in beyond the left / bottom / "
        "right / top edge")


@pytest.mark.slow
def test_the_fit_moves_what_the_layout_left_outside_back_in():
    # the paper path's figure as the layout alone draws it loses its x label at the bottom (a 3-D title
    # beside an equal-aspect map); fitted, nothing is outside
    import matplotlib.pyplot as plt

    from pipeline.config.scenario import load_scenario
    from pipeline.plots.terrain import Z_LABEL_ROOM, draw_surface, draw_top_view, fit_to_canvas

    scenario = load_scenario("paper")
    fig = plt.figure(figsize=(13, 5.8), layout="constrained")
    fig.get_layout_engine().set(rect=Z_LABEL_ROOM)
    ax, ax_3d = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2, projection="3d")
    fig.colorbar(draw_top_view(ax, scenario.terrain), ax=ax, shrink=0.85, label="terrain")
    ax.set(xlim=(-20.0, 115.0), ylim=(-5.0, 118.0))
    draw_surface(ax_3d, scenario.terrain, ceiling_m=150.0)
    ax_3d.set_title("3-D view")
    fig.suptitle("paper")
    assert overflow_in(fig)[1] > PIXEL_IN  # the layout's own result: the x label below the canvas
    assert max(overflow_in(fit_to_canvas(fig))) < PIXEL_IN
    plt.close(fig)
