"""The flight log's rows projected in batches (flight/log_rows.py): the same columns and the same last row as
a projection and a goal test per row, also when a batch holds the goal row."""

from __future__ import annotations

import numpy as np

from aircraft.point_mass import PointMassPlant
from aircraft.types import AircraftState, Command, Termination
from flight.closed_loop import fly, initial_condition
from flight.controller import ControllerStats
from flight.l1 import L1Controller
from flight.log import FLIGHT_COLUMNS
from flight.log_rows import BATCH_ROWS, PROJECTION_COLUMNS, RAW_COLUMNS, LogRows
from flight.paths import s_curve_climb, straight_line
from flight.reference import reference_from_samples
from tests.helpers.tracking import ENVELOPE, LAGS

STATS = ControllerStats(0, 1, 1e-4, 0, "", 1e-4)
COMMAND = Command(0.0, 0.0, 50.0)


def _states(points: np.ndarray, period_s: float = 0.05) -> list[AircraftState]:
    velocity = np.gradient(points, period_s, axis=0)
    return [AircraftState(t_s=k * period_s, position_m=p, velocity_mps=v, roll_rad=0.0, pitch_rad=0.0, yaw_rad=0.0,
                          airspeed_mps=50.0) for k, (p, v) in enumerate(zip(points, velocity))]


def _first_goal_row(reference, positions, window_m, goal_radius_m) -> int:
    s = 0.0
    for k, p in enumerate(positions):  # the goal test of a projection per row
        s = reference.project(p, s, window_m).s_m
        offset = p - reference.goal_m
        near_end = s >= reference.length_m - 2.0 * goal_radius_m - window_m
        if (near_end and np.linalg.norm(offset) <= goal_radius_m) or (
                s >= reference.length_m - 1e-6 and offset @ reference.tangent[-1] >= 0.0):
            return k
    raise AssertionError("no goal row")


def test_rows_projected_late_have_the_columns_and_the_goal_row_of_a_projection_per_row():
    reference = reference_from_samples(straight_line(1000.0, start_m=(0.0, 0.0, 300.0)))
    x = np.arange(0.0, 1100.0, 2.5)  # 50 m/s at 20 Hz, on past the goal
    points = np.column_stack([x, 3.0 * np.sin(x / 80.0), 300.0 + np.cos(x / 50.0)])
    goal = _first_goal_row(reference, points, 250.0, 20.0)
    rows = LogRows(reference, window_m=250.0, goal_radius_m=20.0)
    asked = []
    for k, state in enumerate(_states(points)):
        rows.add(state, COMMAND, STATS)
        if rows.may_reach_goal():
            asked.append(k)
            if rows.goal_reached():
                break
    assert k == goal and 0 < len(asked) < goal / 10  # few rows ask for the projection of those before them
    columns = rows.columns()
    assert np.array_equal(columns["x_m"], points[:goal + 1, 0])
    projections = [reference.project(points[0], 0.0, 250.0)]
    for p in points[1:goal + 1]:
        projections.append(reference.project(p, projections[-1].s_m, 250.0))
    assert len(columns["arc_length_m"]) > 2 * BATCH_ROWS
    assert np.array_equal(columns["arc_length_m"], [q.s_m for q in projections])
    assert np.allclose(columns["lateral_cross_track_m"], [q.lateral_m for q in projections], rtol=0, atol=1e-9)


def test_a_flight_ends_at_the_first_row_a_per_row_goal_test_would_end_it():
    reference = reference_from_samples(s_curve_climb(600.0, start_m=(0.0, 0.0, 500.0)))
    log = fly(PointMassPlant(LAGS), L1Controller(ENVELOPE), reference, initial=initial_condition(reference, 50.0),
              seed=0, controller_rate_hz=10.0, goal_radius_m=25.0, max_time_s=200.0)
    assert log.termination is Termination.GOAL_REACHED
    c = log.columns
    positions = np.column_stack([c["x_m"], c["y_m"], c["z_m"]])
    assert len(positions) > 3 * BATCH_ROWS
    assert _first_goal_row(reference, positions, 4.0 * 50.0 + 50.0, 25.0) == len(positions) - 1
    assert log.controller_steps["t_s"][-1] <= c["t_s"][-1]


def test_the_raw_and_projected_columns_are_the_flight_logs_columns():
    assert sorted(RAW_COLUMNS + PROJECTION_COLUMNS) == sorted(FLIGHT_COLUMNS)
