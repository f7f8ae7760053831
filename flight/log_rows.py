"""The flight log's rows during a flight, projected on the path after it, and the goal test.

A log row needs the aircraft's projection on the path (arc length, cross-track offsets, the
reference point); the closed loop's goal test needs the arc length too. Projected row by row in
the loop, between JSBSim steps that evict its data and code from the caches, the log cost as much
CPU as a third of the plant. Here a row is kept raw and projected later, many rows at a time
(:meth:`flight.reference.Reference.project_sequence_s`: the same arc lengths as one projection per
row, each from the one before; offsets vectorized): at the end of the flight, or as soon as a row
could end it. A row can reach the goal only within the goal radius of it or past the plane
through the goal across the path's end tangent (:meth:`LogRows.may_reach_goal`, a test on the
position alone), so only such a row asks for the projection of the rows before it and runs the
goal test: the flight ends at the same row, with the same columns, as with a projection per row.
"""

from __future__ import annotations

import math

import numpy as np

from flight.reference import Reference

BATCH_ROWS = 50  # rows projected and offset together (bounds the arrays of one batch)
_SLACK_M = 1e-6  # the position test's margin over the goal test's own rounding

# Row layout while flying: the state, the command and the controller's statistics (the rest of
# flight.log.FLIGHT_COLUMNS is the projection, filled in later).
RAW_COLUMNS = (
    "t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "roll_rad", "pitch_rad", "yaw_rad",
    "airspeed_mps", "terrain_m", "cmd_bank_rad", "cmd_flight_path_rad", "cmd_airspeed_mps",
    "solver_status", "solver_iterations", "solve_time_s", "fallback", "wind_x_mps", "wind_y_mps", "wind_z_mps",
)
PROJECTION_COLUMNS = ("cross_track_m", "lateral_cross_track_m", "vertical_cross_track_m", "arc_length_m",
                      "ref_x_m", "ref_y_m", "ref_z_m")


class LogRows:
    """Rows of one flight: :meth:`add` per row, :meth:`goal_reached` on a row that :meth:`may_reach_goal`,
    :meth:`columns` at the end.

    ``goal_radius_m`` and ``window_m`` (the projection's forward search window) define the goal
    test of :func:`flight.closed_loop.fly`: a row ends the flight when it is within the goal
    radius while projected near the path's end (a loop may pass the goal early), or has passed
    the path's end.
    """

    def __init__(self, reference: Reference, *, window_m: float, goal_radius_m: float):
        self.reference, self.window_m, self.goal_radius_m = reference, float(window_m), float(goal_radius_m)
        length = reference.length_m
        self._goal_test_from_m = min(length - 2.0 * goal_radius_m - window_m, length - 1e-6)
        self._near_end_from_m = length - 2.0 * goal_radius_m - window_m
        self._goal_and_tangent = (*reference.goal_m.tolist(), *reference.tangent[-1].tolist())
        self._reach_sq_m2 = (self.goal_radius_m + _SLACK_M) ** 2
        self._rows: list[tuple] = []
        self._projected: list[np.ndarray] = []  # (k, 7) blocks in PROJECTION_COLUMNS order
        self._n_projected = 0
        self._s_m = 0.0  # the arc length of the last projected row

    def __len__(self) -> int:
        return len(self._rows)

    def add(self, state, command, stats) -> None:
        """One row at ``state``."""
        x, y, z = state.position_m.tolist()
        vx, vy, vz = state.velocity_mps.tolist()
        wx, wy, wz = state.wind_mps.tolist()
        self._rows.append((state.t_s, x, y, z, vx, vy, vz, state.roll_rad, state.pitch_rad, state.yaw_rad,
                           state.airspeed_mps, state.terrain_m, command.bank_rad, command.flight_path_rad,
                           command.airspeed_mps, stats.status, stats.iterations, stats.solve_time_s, stats.fallback,
                           wx, wy, wz))

    def may_reach_goal(self) -> bool:
        """Whether the last row is within the goal radius of the goal or past the goal's plane (else it
        cannot end the flight, whatever its projection)."""
        distance_sq_m2, along_m = self._goal_offset()
        return distance_sq_m2 <= self._reach_sq_m2 or along_m >= -_SLACK_M

    def goal_reached(self) -> bool:
        """The goal test on the last row (every row before it projected first)."""
        self._project()
        s_m = self._s_m
        if s_m < self._goal_test_from_m:
            return False
        distance_sq_m2, along_m = self._goal_offset()
        within = math.sqrt(distance_sq_m2) <= self.goal_radius_m
        passed = s_m >= self.reference.length_m - 1e-6 and along_m >= 0.0
        return (s_m >= self._near_end_from_m and within) or passed

    def _goal_offset(self) -> tuple[float, float]:
        """The last row's squared distance to the goal, and its offset from the goal along the path's last tangent."""
        _, x, y, z = self._rows[-1][:4]
        gx, gy, gz, tx, ty, tz = self._goal_and_tangent
        ox, oy, oz = x - gx, y - gy, z - gz
        return ox * ox + oy * oy + oz * oz, ox * tx + oy * ty + oz * tz

    def _project(self) -> None:
        """Project every row not projected yet, a batch at a time."""
        reference = self.reference
        while self._n_projected < len(self._rows):
            start = self._n_projected
            rows = self._rows[start:start + BATCH_ROWS]
            if len(rows) == 1:  # one row (the usual case near the goal): plain floats cost less than arrays
                q = reference.project(rows[0][1:4], self._s_m, self.window_m)
                block = np.array([[q.distance_m, q.lateral_m, q.vertical_m, q.s_m, *q.point_m]])
            else:
                positions = np.array([row[1:4] for row in rows])
                s = reference.project_sequence_s(positions, self._s_m, self.window_m)
                offsets = reference.offsets(positions, s)
                point = offsets["point_m"]
                block = np.column_stack([offsets["distance_m"], offsets["lateral_m"], offsets["vertical_m"], s,
                                         point[:, 0], point[:, 1], point[:, 2]])
            self._projected.append(block)
            self._n_projected, self._s_m = start + len(rows), float(block[-1, 3])

    def columns(self) -> dict[str, np.ndarray]:
        """Every column of the rows (the rows still waiting are projected here)."""
        self._project()
        n = len(self._rows)
        raw = np.array(self._rows, dtype=float).reshape((n, len(RAW_COLUMNS)))
        projected = np.vstack(self._projected) if self._projected else np.empty((0, len(PROJECTION_COLUMNS)))
        columns = {name: raw[:, i] for i, name in enumerate(RAW_COLUMNS)}
        columns.update({name: projected[:, i] for i, name in enumerate(PROJECTION_COLUMNS)})
        return columns
