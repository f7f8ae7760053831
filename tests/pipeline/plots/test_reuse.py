"""Report figures on reused axes (pipeline/plots/reuse.py through pipeline/plots/report.py): the same
picture as on new axes, and nothing left of the report drawn before."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from PIL import Image

from pipeline.flyability.trajectory import Trajectory
from pipeline.plots.report import report_figures
from pipeline.plots.reuse import forget_skeletons
from pipeline.reporting import CheckRequest, make_check_report
from tests.helpers.trajectories import LIMITS, line


class Hills:
    """Two hills on a 1200 m x 600 m map: hillshade, contours and a colour scale to draw."""

    x_bounds_m = (0.0, 1200.0)
    y_bounds_m = (-300.0, 300.0)
    max_height_m = 60.0

    def height(self, x_m, y_m):
        x, y = np.asarray(x_m, float), np.asarray(y_m, float)
        return 60.0 * np.exp(-((x - 400.0) ** 2 + y**2) / 2e4) + 35.0 * np.exp(-((x - 900.0) ** 2 + (y - 150.0) ** 2) / 3e4)


def _weave(trajectory: Trajectory, amplitude_m: float, period_s: float) -> Trajectory:
    """The trajectory weaving sideways (curvature to draw), leaving the map when the amplitude is large."""
    t = trajectory.t_s
    position, velocity = trajectory.position_m.copy(), trajectory.velocity_mps.copy()
    position[:, 1] += amplitude_m * np.sin(2 * math.pi * t / period_s)
    velocity[:, 1] += amplitude_m * 2 * math.pi / period_s * np.cos(2 * math.pi * t / period_s)
    return Trajectory(t, position, velocity, cross_track_m=trajectory.cross_track_m)


def _arc(radius_m: float, duration_s: float, altitude_m: float) -> Trajectory:
    """A level turn at 25 m/s (constant curvature: a linear curvature axis) starting east from the origin."""
    t = np.arange(0.0, duration_s, 0.05)
    heading = 25.0 * t / radius_m
    position = np.column_stack([radius_m * np.sin(heading), radius_m * (1 - np.cos(heading)), np.full_like(t, altitude_m)])
    velocity = np.column_stack([25.0 * np.cos(heading), 25.0 * np.sin(heading), 0 * t])
    return Trajectory(t, position, velocity)


def _figures(job: dict, *, reuse: bool) -> dict[str, bytes]:
    return report_figures(Hills(), **job, reuse=reuse)


@pytest.fixture(scope="module")
def jobs() -> tuple[dict, dict]:
    """Two reports that differ in everything drawn: a plan and a weaving flight with violations, wind and
    a climb (a log curvature axis), against a turn planned alone that leaves the map (a linear curvature axis,
    no flight, no cross-track figure)."""
    planned_a = line(climb_rate_mps=6.0, climb_window=(10.0, 14.0))
    flown_a = _weave(line(climb_rate_mps=5.0, climb_window=(11.0, 15.0)), 40.0, 20.0)
    made_a = make_check_report(CheckRequest(terrain=Hills(), limits=LIMITS, planned=planned_a, flown=flown_a, figures=False))
    job_a = {"planned": made_a.planned, "flown": made_a.flown, "cross_track": (flown_a.t_s, {"cross_track_m": flown_a.cross_track_m}),
             "start_m": (0.0, 0.0, 100.0), "goal_m": (975.0, 0.0, 124.0), "wind": (6.0, math.radians(270.0), "moderate")}
    planned_b = _arc(500.0, 60.0, 80.0)
    made_b = make_check_report(CheckRequest(terrain=Hills(), limits=LIMITS, planned=planned_b, figures=False))
    job_b = {"planned": made_b.planned, "start_m": (0.0, 0.0, 80.0), "goal_m": (70.6, 995.0, 80.0), "ceiling_m": 300.0}
    return job_a, job_b


def test_a_report_drawn_on_reused_axes_is_the_picture_drawn_on_new_ones(jobs):
    job_a, job_b = jobs
    new_a, new_b = _figures(job_a, reuse=False), _figures(job_b, reuse=False)
    forget_skeletons()
    first_a = _figures(job_a, reuse=True)
    then_b = _figures(job_b, reuse=True)
    again_a = _figures(job_a, reuse=True)
    assert list(new_a) == list(first_a) == list(again_a) and len(new_a) == 4 and len(new_b) == 3
    for caption in new_a:
        assert first_a[caption] == new_a[caption], caption
        assert again_a[caption] == new_a[caption], f"{caption}: drawn again after another report, it changed"
    for caption in new_b:  # nothing of report A left on B's figures (its flight, legend, colour scale, limits)
        assert then_b[caption] == new_b[caption], caption
    assert all(then_b[c] != new_a[c] for c in new_b)


def test_report_figures_are_page_width_palette_pngs(jobs):
    for png in _figures(jobs[0], reuse=True).values():
        image = Image.open(io.BytesIO(png))
        assert image.mode == "P" and image.width == 1100
