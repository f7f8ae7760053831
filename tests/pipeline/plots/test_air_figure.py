"""The flight in the air against time (pipeline/plots/report.py's air_figure): bank, airspeed and the climb
through the air, each against the limit the flight was judged by and the planning limit beside it, the plan's
own bank and climb through the wind, the violations shaded."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.flyability.report import operating_speeds
from pipeline.plots.report import air_figure
from tests.helpers.figure_cases import windy_turn_report


@pytest.fixture(scope="module")
def drawn():
    scenario, made = windy_turn_report(figures=False)
    fig = air_figure(flown=made.flown, planned=made.planned, operating=operating_speeds(scenario), energy_window_s=7.1)
    return scenario, made, fig


def _constant_lines(ax) -> list[float]:
    """The y of every horizontal line of the axes (a limit that is the same at every altitude flown)."""
    out = []
    for line in ax.lines:
        y = np.asarray(line.get_ydata(), float)
        if len(y) > 2 and np.ptp(y) < 1e-9:
            out.append(float(y[0]))
    return out


def test_bank_against_the_airframes_limit_and_the_planned_turns_bank(drawn):
    _, made, fig = drawn
    ax_bank = fig.axes[0]
    flown_line = ax_bank.lines[0]
    assert np.allclose(flown_line.get_ydata(), np.degrees(made.flown.series["bank"]))
    limits = _constant_lines(ax_bank)
    assert any(abs(y - 30.0) < 1e-6 for y in limits)  # the autopilot's clamp: what the flight is judged by
    assert any(abs(y - 25.0) < 1e-3 for y in limits)  # the planning turn: 30 deg less its 5 deg margin
    # the plan's bank through the wind: its ground circle of 200 m asks for more than 25 deg downwind, less upwind
    plan_bank = ax_bank.lines[2].get_ydata()
    assert np.nanmax(plan_bank) > 25.0 > np.nanmin(plan_bank[plan_bank > 1.0])
    assert "flown up to 32.5, limit 30; planned turns 25" in ax_bank.get_title()
    # the flight's sustained bank violation (32.5 deg for the whole turn) shaded over the turn's time
    spans = [p for p in ax_bank.patches if p.get_height() == 1.0]
    assert spans and min(p.get_x() for p in spans) == pytest.approx(12.0, abs=0.1)


def test_airspeed_against_the_stall_and_the_minimum_operating_speed(drawn):
    scenario, made, fig = drawn
    ax_speed = fig.axes[1]
    z = made.flown.position_m[:, 2]
    stall = made.flown.limit_series["low_airspeed"]
    low, high = operating_speeds(scenario).at(z)
    ys = [np.asarray(line.get_ydata(), float) for line in ax_speed.lines]
    assert any(len(y) == len(z) and np.allclose(y, stall) for y in ys)
    assert any(len(y) == len(z) and np.allclose(y, low) for y in ys) and any(len(y) == len(z) and np.allclose(y, high) for y in ys)
    assert np.all(low > stall * 1.2)  # the aerosonde plans at 1.3 x its stall speed
    assert "stall 16.0" in ax_speed.get_title() and "operating 20.8" in ax_speed.get_title()


def test_climb_through_the_air_against_the_airframes_and_the_planning_climb(drawn):
    _, made, fig = drawn
    ax_climb = fig.axes[2]
    z = made.flown.position_m[:, 2]
    flown_climb = np.degrees(made.flown.series["climb"])
    assert np.allclose(ax_climb.lines[0].get_ydata(), flown_climb)
    assert max(flown_climb) == pytest.approx(math.degrees(math.asin(2.0 / 25.0)), abs=0.3)  # 2 m/s at 25 m/s
    ys = [np.asarray(line.get_ydata(), float) for line in ax_climb.lines]
    aircraft = np.degrees(made.flown.limit_series["climb"])
    planning = np.degrees(made.planned.limits.at_altitudes("max_climb_rad", z))
    assert any(len(y) == len(z) and np.allclose(y, aircraft) for y in ys)
    assert any(len(y) == len(z) and np.allclose(y, planning) for y in ys) and np.all(planning < aircraft)
    assert "energy climb over 7.1 s" in ax_climb.get_title()
