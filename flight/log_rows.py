"""The flight log's rows during a flight, projected on the path in batches, and the goal test on them.

A log row needs the aircraft's projection on the path (arc length, cross-track offsets, the
reference point), and the closed loop's goal test needs the arc length. Projecting row by row
cost as much CPU as a third of the plant; here rows are kept raw and projected a batch at a
time (:meth:`flight.reference.Reference.project_sequence_s`: the same arc lengths as one
projection per row, each from the one before) with the offsets vectorized, and the goal test runs
on each batch. A batch is about a second of rows while the goal is out of reach, and one row
when it may be in reach, so a flight ends at the same row as with a test per row; should a batch still
hold the goal row (an arc length that jumped ahead), the rows after it are dropped
(:attr:`LogRows.goal_row`), so the log ends exactly where a per-row test would have ended it.
"""

from __future__ import annotations

import math

import numpy as np

from flight.reference import Reference

BATCH_ROWS = 50  # rows projected together while the goal is out of reach (2.5 s at the 20 Hz log)

# Row layout while flying: the state, the command and the controller's statistics (the rest of
# flight.log.FLIGHT_COLUMNS is the projection, filled in by the batches).
RAW_COLUMNS = (
    "t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "roll_rad", "pitch_rad", "yaw_rad",
    "airspeed_mps", "terrain_m", "cmd_bank_rad", "cmd_flight_path_rad", "cmd_airspeed_mps",
    "solver_status", "solver_iterations", "solve_time_s", "fallback",
)
PROJECTION_COLUMNS = ("cross_track_m", "lateral_cross_track_m", "vertical_cross_track_m", "arc_length_m",
                      "ref_x_m", "ref_y_m", "ref_z_m")


class LogRows:
    """Rows of one flight; :meth:`add` per row, :meth:`project` when :meth:`due`, :meth:`columns` at the end.

    ``goal_radius_m`` and ``window_m`` (the projection's forward search window) define the goal
    test of :func:`flight.closed_loop.fly`: a goal-test row ends the flight when it is within the
    goal radius while projected near the path's end, or has passed the path's end.
    """

    def __init__(self, reference: Reference, *, window_m: float, goal_radius_m: float):
        self.reference, self.window_m, self.goal_radius_m = reference, float(window_m), float(goal_radius_m)
        length = reference.length_m
        # Below this arc length neither goal condition can hold: far from it, rows wait for a batch.
        self.goal_test_from_m = min(length - 2.0 * goal_radius_m - window_m, length - 1e-6)
        self._near_end_from_m = length - 2.0 * goal_radius_m - window_m  # a loop may pass the goal early
        self._rows: list[tuple] = []
        self._goal_tests: list[bool] = []
        self._projected: list[np.ndarray] = []  # (k, 7) blocks in PROJECTION_COLUMNS order
        self._n_projected = 0
        self.s_m = 0.0  # the arc length of the last projected row
        self.goal_row: int | None = None  # index of the row that reached the goal
        self._goal_and_tangent = (*reference.goal_m.tolist(), *reference.tangent[-1].tolist())

    def __len__(self) -> int:
        return len(self._rows)

    def add(self, state, command, stats, *, goal_test: bool) -> None:
        """One row at ``state`` (``goal_test``: whether this row may end the flight at the goal)."""
        x, y, z = state.position_m.tolist()
        vx, vy, vz = state.velocity_mps.tolist()
        self._rows.append((state.t_s, x, y, z, vx, vy, vz, state.roll_rad, state.pitch_rad, state.yaw_rad,
                           state.airspeed_mps, state.terrain_m, command.bank_rad, command.flight_path_rad,
                           command.airspeed_mps, stats.status, stats.iterations, stats.solve_time_s, stats.fallback))
        self._goal_tests.append(goal_test)

    def due(self, position_m, ground_speed_mps: float, log_period_s: float) -> bool:
        """Whether the rows waiting should be projected now: a full batch, or as many rows as the
        aircraft needs, at twice its ground speed, to come within the goal radius or up to the goal's
        plane (one row when it is there), once the arc length nears the goal test's start.

        Only the cost depends on this guess: a batch that holds the goal row ends the log there.
        """
        waiting = len(self._rows) - self._n_projected
        if waiting >= BATCH_ROWS:
            return True
        step_m = 2.0 * ground_speed_mps * log_period_s  # the farthest the aircraft gets per row, generously
        if self.s_m + BATCH_ROWS * step_m < self.goal_test_from_m:
            return False
        x, y, z = position_m.tolist()
        gx, gy, gz, tx, ty, tz = self._goal_and_tangent
        ox, oy, oz = x - gx, y - gy, z - gz
        to_goal_m = min(math.sqrt(ox * ox + oy * oy + oz * oz) - self.goal_radius_m, -(ox * tx + oy * ty + oz * tz))
        return waiting * step_m >= to_goal_m

    def project(self) -> bool:
        """Project the waiting rows and run the goal test on them; True if one reached the goal."""
        start = self._n_projected
        if start == len(self._rows) or self.goal_row is not None:
            return self.goal_row is not None
        if start == len(self._rows) - 1:  # one row (near the goal): plain floats cost less than arrays
            return self._project_one()
        raw = np.array(self._rows[start:], dtype=float)
        positions = raw[:, 1:4]
        s = self.reference.project_sequence_s(positions, self.s_m, self.window_m)
        offsets = self.reference.offsets(positions, s)
        point = offsets["point_m"]
        self._projected.append(np.column_stack([offsets["distance_m"], offsets["lateral_m"], offsets["vertical_m"], s,
                                                point[:, 0], point[:, 1], point[:, 2]]))
        self._n_projected, self.s_m = len(self._rows), float(s[-1])
        reached = self._goal_reached(positions, s) & np.array(self._goal_tests[start:], dtype=bool)
        if reached.any():
            self.goal_row = start + int(np.argmax(reached))
        return self.goal_row is not None

    def _project_one(self) -> bool:
        row = self._rows[-1]
        position = row[1:4]
        q = self.reference.project(position, self.s_m, self.window_m)
        self._projected.append(np.array([[q.distance_m, q.lateral_m, q.vertical_m, q.s_m, *q.point_m]]))
        self._n_projected, self.s_m = len(self._rows), q.s_m
        if self._goal_tests[-1] and self._goal_reached_one(position, q.s_m):
            self.goal_row = len(self._rows) - 1
        return self.goal_row is not None

    def _goal_reached_one(self, position: tuple, s_m: float) -> bool:
        """:meth:`_goal_reached` for one row on plain floats."""
        gx, gy, gz, tx, ty, tz = self._goal_and_tangent
        ox, oy, oz = position[0] - gx, position[1] - gy, position[2] - gz
        if s_m < self.goal_test_from_m:
            return False
        within = math.sqrt(ox * ox + oy * oy + oz * oz) <= self.goal_radius_m
        passed = s_m >= self.reference.length_m - 1e-6 and ox * tx + oy * ty + oz * tz >= 0.0
        return (s_m >= self._near_end_from_m and within) or passed

    def _goal_reached(self, positions: np.ndarray, s: np.ndarray) -> np.ndarray:
        reference = self.reference
        offset = positions - reference.goal_m
        near_end = s >= self._near_end_from_m
        within = np.sqrt(np.sum(offset * offset, axis=1)) <= self.goal_radius_m
        passed = (s >= reference.length_m - 1e-6) & (offset @ reference.tangent[-1] >= 0.0)
        return (s >= self.goal_test_from_m) & ((near_end & within) | passed)

    def columns(self) -> tuple[dict[str, np.ndarray], int]:
        """Every column of the rows kept (all rows, or up to the goal row), and how many rows that is."""
        self.project()
        n = len(self._rows) if self.goal_row is None else self.goal_row + 1
        raw = np.array(self._rows[:n], dtype=float).reshape((n, len(RAW_COLUMNS)))
        projected = (np.vstack(self._projected) if self._projected else np.empty((0, len(PROJECTION_COLUMNS))))[:n]
        columns = {name: raw[:, i] for i, name in enumerate(RAW_COLUMNS)}
        columns.update({name: projected[:, i] for i, name in enumerate(PROJECTION_COLUMNS)})
        return columns, n
