"""pipeline.flyability.kinds: a violation kind is one row of the table; a kind defined here, and only
here, is checked, summarized, given as a reason, written to report.json, shown in the HTML tables
and drawn in the report's figures."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.flyability import kinds
from pipeline.flyability.checker import check
from pipeline.flyability.kinds import MAX, ViolationKind, kind, kind_names, registered, violation_columns
from pipeline.flyability.trajectory import Trajectory
from pipeline.reporting import CheckRequest, make_check_report
from tests.helpers.trajectories import LIMITS, FlatMap

SPEED_LIMIT_MPS = 30.0


def _ground_speed_mps(samples: kinds.Samples) -> np.ndarray:
    return np.linalg.norm(samples.velocity_mps[:, :2], axis=1)


GROUND_SPEED = ViolationKind(
    name="ground_speed", label="ground speed", unit="m/s", display_unit="m/s", display_scale=1.0, display_format=".1f",
    direction=MAX, series=_ground_speed_mps, limit="max_ground_speed_mps", tolerant=False, colour="tab:brown",
    marker="*", heading="flies too fast over the ground", words=lambda worst, limit: f"{worst:.1f} m/s, at most {limit:.1f} m/s",
    asked="more ground speed than allowed", default_limit=SPEED_LIMIT_MPS,
)


def _speeding_flight() -> Trajectory:
    """Level at 25 m/s, a smooth surge to 35 m/s at t = 15 s and back by 25 s: over the limit from 10 s to 20 s."""
    t = np.arange(0.0, 40.0, 0.05)
    surge = np.where((t >= 5.0) & (t <= 25.0), np.sin(np.pi * (t - 5.0) / 20.0) ** 2, 0.0)
    speed = 25.0 + 10.0 * surge
    x = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))])
    return Trajectory(t, np.column_stack([x, 0 * t, np.full_like(t, 100.0)]), np.column_stack([speed, 0 * t, 0 * t]))


def test_a_kind_lives_in_the_table_only_while_registered():
    before = kind_names()
    with registered(GROUND_SPEED):
        assert kind_names() == (*before, "ground_speed") and kind("ground_speed") is GROUND_SPEED
        assert {"planned_ground_speed", "flown_ground_speed"} <= set(violation_columns())
        with pytest.raises(ValueError, match="exists"):
            with registered(GROUND_SPEED):
                pass
    assert kind_names() == before
    with pytest.raises(KeyError):
        kind("ground_speed")


def test_a_new_kind_is_checked_reported_and_drawn():
    flight = _speeding_flight()
    with registered(GROUND_SPEED):
        result = check(flight, LIMITS, FlatMap(), source="flown")
        (violation,) = [v for v in result.violations if v.kind == "ground_speed"]
        assert violation.sustained and violation.t_start_s == pytest.approx(10.0, abs=0.1)
        assert violation.t_end_s == pytest.approx(20.0, abs=0.1)
        assert violation.worst == pytest.approx(35.0, abs=0.02) and violation.limit == SPEED_LIMIT_MPS and violation.unit == "m/s"
        assert result.summary()["max_ground_speed_mps"] == violation.worst

        made = make_check_report(CheckRequest(terrain=FlatMap(), limits=LIMITS, flown=flight, termination="goal_reached"))
        assert made.verdict.verdict == "NOT_FLYABLE"
        (reason,) = made.report["reasons"]
        assert reason.startswith("flown: flies too fast over the ground: 35.0 m/s, at most 30.0 m/s; 1 sustained interval at t = 10.")
        (record,) = made.report["violations"]["flown"]
        assert record["kind"] == "ground_speed" and record["limit"] == SPEED_LIMIT_MPS and record["unit"] == "m/s"
        assert made.report["limits"]["max_ground_speed_mps"] == SPEED_LIMIT_MPS
        assert made.report["checks"]["flown"]["max_ground_speed_mps"] == violation.worst
        # the HTML tables: the violation's row in its units, the limit and the flight's extreme
        assert "<td class='l'>ground_speed</td>" in made.html and "<td>35.0</td><td>30.0</td><td>-5.0</td><td class='l'>m/s</td>" in made.html
        assert "<th class='l'>max ground speed (m/s)</th><td class='l'>30.0</td>" in made.html
        assert "<th class='l'>max ground speed (m/s)</th><td>35.0</td>" in made.html
        # the overview figure marks the interval in the kind's colour and names it in the legend
        from matplotlib.colors import to_rgba

        from pipeline.plots.report import overview_figure

        figure = overview_figure(FlatMap(), flown=result)
        labels = [text.get_text() for legend in figure.legends for text in legend.get_texts()]
        assert "ground speed violation" in labels
        drawn = [line for ax in figure.axes for line in ax.get_lines() if to_rgba(line.get_color()) == to_rgba("tab:brown")]
        assert any(line.get_marker() == "*" for line in drawn) and any(len(line.get_xdata()) > 100 for line in drawn)
    assert "ground_speed" not in kind_names()  # and the table is as it was: the same flight is flyable again
    assert make_check_report(CheckRequest(terrain=FlatMap(), limits=LIMITS, flown=flight, termination="goal_reached",
                             figures=False)).verdict.verdict == "FLYABLE"
