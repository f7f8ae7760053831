"""The scenario overview figure (pipeline/plots/batch.py): verdict markers along the tracks, map exits."""

from __future__ import annotations

import io

import numpy as np
from PIL import Image

from pipeline.plots.batch import JobTracks, _verdict_point, leaves_map, read_flown, scenario_figure
from pipeline.plots.reuse import forget_skeletons


def _track(planner: str, verdict: str, offset_m: float) -> JobTracks:
    s = np.linspace(0.0, 1.0, 50)
    flown = np.column_stack([100.0 + 800.0 * s, 100.0 + 800.0 * s + offset_m * np.sin(np.pi * s), np.full(50, 200.0)])
    return JobTracks(planner=planner, verdict=verdict, label=planner, planned_m=flown, flown_m=flown,
                     violations=(("curvature", flown[20:25]),))


def test_verdict_markers_are_staggered_along_the_tracks_not_stacked_at_the_goal():
    track = _track("ipso", "FLYABLE", 0.0).flown_m
    points = [_verdict_point(track, i, 4) for i in range(4)]
    assert len({tuple(p) for p in points}) == 4
    assert all(np.linalg.norm(p - track[-1]) > 100.0 for p in points)


def test_leaving_the_map_is_detected():
    inside, outside = _track("ipso", "FLYABLE", 0.0), _track("cpso", "NOT_FLYABLE", 800.0)
    bounds = ((0.0, 1000.0), (0.0, 1000.0))
    assert not leaves_map(inside, *bounds) and leaves_map(outside, *bounds)


def test_scenario_figure_is_a_page_width_palette_png():
    from pipeline.config.scenario import load_scenario

    scenario = load_scenario("open_plains")
    png = scenario_figure(scenario, [_track("ipso", "FLYABLE", 0.0), _track("cpso", "NOT_FLYABLE", 300.0)],
                          wind=(6.0, np.radians(270.0), "moderate"))
    image = Image.open(io.BytesIO(png))
    assert image.mode == "P" and image.width == 1100 and len(png) < 150_000


def test_a_scenario_figure_on_reused_axes_is_the_one_on_new_axes():
    from pipeline.config.scenario import load_scenario

    plains, ridge = load_scenario("open_plains"), load_scenario("windy_ridge")
    tracks_a = [_track("ipso", "FLYABLE", 0.0), _track("cpso", "NOT_FLYABLE", 300.0)]
    tracks_b = [_track("abc", "ERROR", 2500.0)]  # leaves the map: a wider view, the map's edge, another title
    wind = (6.0, np.radians(270.0), "moderate")
    new_a = scenario_figure(plains, tracks_a, wind=wind, reuse=False)
    new_b = scenario_figure(ridge, tracks_b, reuse=False)
    forget_skeletons()
    drawn = [scenario_figure(plains, tracks_a, wind=wind), scenario_figure(ridge, tracks_b),
             scenario_figure(plains, tracks_a, wind=wind)]
    assert drawn == [new_a, new_b, new_a] and new_a != new_b


def test_a_flight_log_is_read_by_its_column_names_and_a_broken_one_gives_no_track(tmp_path):
    log = tmp_path / "flight.csv"
    log.write_text("z_m,t_s,y_m,x_m,solver_status\n3,0,2,1,1\n6,0.5,5,4,1\n")
    assert read_flown(tmp_path).tolist() == [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [4.0, 5.0, 6.0]]  # the last row kept
    for text in ("", "t_s,x_m,y_m,z_m\n", "t_s,x_m,y_m\n0,1,2\n", "t_s,x_m,y_m,z_m\n0,1,2,x\n", "t_s,x_m,y_m,z_m\n0,1,2,3\n1,2\n"):
        log.write_text(text)
        assert read_flown(tmp_path) is None, repr(text)


def test_start_and_goal_are_in_the_legend_and_the_start_looks_like_no_verdict():
    from matplotlib.markers import MarkerStyle

    from pipeline.config.scenario import load_scenario
    from pipeline.flyability.verdict import VERDICT_MARKERS
    from pipeline.plots.batch import draw_scenario_figure

    fig = draw_scenario_figure(load_scenario("open_plains"), [_track("cmaes", "FLYABLE", 0.0)], reuse=False)
    (legend,) = fig.legends
    entries = {text.get_text(): handle for text, handle in zip(legend.get_texts(), legend.legend_handles)}
    assert {"start", "goal", "FLYABLE", "NOT_FLYABLE", "ERROR"} <= set(entries)

    def outline(marker) -> np.ndarray:
        style = MarkerStyle(marker)
        return style.get_path().transformed(style.get_transform()).vertices

    start = outline(entries["start"].get_marker())
    for verdict, (marker, _) in VERDICT_MARKERS.items():
        shape = outline(marker)
        assert shape.shape != start.shape or not np.allclose(shape, start), f"the start marker is {verdict}'s"
    # and on the map the start is drawn with that marker at the scenario's start
    top = fig.axes[0]
    (start_line,) = [line for line in top.lines if line.get_label() == "start"]
    assert np.allclose(outline(start_line.get_marker()), start)
    assert tuple(start_line.get_xydata()[0]) == (150.0, 150.0)
