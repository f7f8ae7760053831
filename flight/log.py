"""The flight log: fixed columns (docs/report-schema.md), the end of the flight, and its tracking summary.

Rows are logged at ``log_rate_hz`` (20 Hz by default: every 6th plant step at 120 Hz) plus the
last state. Controller statistics are also kept once per control step (``controller_steps``),
which is what the solve-time and fallback figures of :func:`tracking_summary` are computed from.
"""

from __future__ import annotations

import io
import types
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from aircraft.types import Termination
from flightworthy.arrays import readonly

FLIGHT_COLUMNS = (
    "t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "roll_rad", "pitch_rad", "yaw_rad",
    "airspeed_mps", "terrain_m", "cross_track_m", "lateral_cross_track_m", "vertical_cross_track_m",
    "arc_length_m", "ref_x_m", "ref_y_m", "ref_z_m",
    "cmd_bank_rad", "cmd_flight_path_rad", "cmd_airspeed_mps",
    "solver_status", "solver_iterations", "solve_time_s", "fallback",
    "wind_x_mps", "wind_y_mps", "wind_z_mps",
)
CONTROLLER_STEP_COLUMNS = ("t_s", "solver_status", "solver_iterations", "solve_time_s", "fallback", "solve_cpu_time_s")


def _readonly_columns(columns: Mapping[str, np.ndarray], names) -> Mapping[str, np.ndarray]:
    return types.MappingProxyType({name: readonly(columns[name]) for name in names})


@dataclass(frozen=True)
class FlightLog:
    """One flight. ``columns`` maps each name of :data:`FLIGHT_COLUMNS` to a read-only array."""

    columns: Mapping[str, np.ndarray]
    controller_steps: Mapping[str, np.ndarray]
    termination: Termination
    controller: str
    controller_rate_hz: float
    plant_dt_s: float
    log_rate_hz: float
    wall_time_s: float
    cpu_time_s: float  # process CPU time: the speed measure that survives a busy machine
    path_length_m: float
    goal_distance_m: float  # distance to the goal at the end
    goal_radius_m: float
    plant_cpu_s: float = 0.0  # CPU time spent stepping the plant (JSBSim and the autopilot)
    controller_cpu_s: float = 0.0  # CPU time spent in controller steps (solver included)

    def __post_init__(self) -> None:
        object.__setattr__(self, "columns", _readonly_columns(self.columns, FLIGHT_COLUMNS))
        object.__setattr__(self, "controller_steps", _readonly_columns(self.controller_steps, CONTROLLER_STEP_COLUMNS))

    @property
    def duration_s(self) -> float:
        t = self.columns["t_s"]
        return float(t[-1] - t[0]) if len(t) else 0.0

    @property
    def real_time_factor(self) -> float:
        return self.duration_s / self.wall_time_s if self.wall_time_s > 0 else 0.0


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else 0.0


def _max_abs(values: np.ndarray) -> float:
    return float(np.max(np.abs(values))) if len(values) else 0.0


def tracking_summary(log: FlightLog) -> dict:
    """Cross-track RMS/max (3-D, lateral, vertical), solve times, fallbacks, real-time factor, end."""
    c, k = log.columns, log.controller_steps
    solved = k["solver_status"] >= 0
    solve, solve_cpu = k["solve_time_s"][solved], k["solve_cpu_time_s"][solved]
    fallback = k["fallback"]

    def pct(q, values=solve):
        return float(np.percentile(values, q)) if len(values) else 0.0

    return {
        "controller": log.controller,
        "termination": log.termination.value,
        "duration_s": log.duration_s,
        "path_length_m": log.path_length_m,
        "arc_length_flown_m": float(c["arc_length_m"][-1]) if len(c["arc_length_m"]) else 0.0,
        "goal_distance_m": log.goal_distance_m,
        "goal_radius_m": log.goal_radius_m,
        "cross_track_rms_m": _rms(c["cross_track_m"]),
        "cross_track_max_m": _max_abs(c["cross_track_m"]),
        "lateral_cross_track_rms_m": _rms(c["lateral_cross_track_m"]),
        "lateral_cross_track_max_m": _max_abs(c["lateral_cross_track_m"]),
        "vertical_cross_track_rms_m": _rms(c["vertical_cross_track_m"]),
        "vertical_cross_track_max_m": _max_abs(c["vertical_cross_track_m"]),
        "min_clearance_m": float(np.min(c["z_m"] - c["terrain_m"])) if len(c["z_m"]) else 0.0,
        "max_abs_roll_rad": _max_abs(c["roll_rad"]),
        "controller_steps": int(len(k["t_s"])),
        "solve_time_median_s": pct(50),
        "solve_time_p95_s": pct(95),
        "solve_time_max_s": float(np.max(solve)) if len(solve) else 0.0,
        "solve_cpu_time_median_s": pct(50, solve_cpu),
        "solve_cpu_time_p95_s": pct(95, solve_cpu),
        "solver_failures": int(np.sum(k["solver_status"] == 2)),
        "fallbacks": int(np.sum(fallback > 0)),
        "fallbacks_shifted_plan": int(np.sum(fallback == 1)),
        "fallbacks_guidance_law": int(np.sum(fallback == 2)),
        "wall_time_s": log.wall_time_s,
        "real_time_factor": log.real_time_factor,
        "cpu_time_s": log.cpu_time_s,
        "cpu_real_time_factor": log.duration_s / log.cpu_time_s if log.cpu_time_s > 0 else 0.0,
        **_time_shares(log, float(np.sum(solve))),
        "controller_rate_hz": log.controller_rate_hz,
        "plant_rate_hz": 1.0 / log.plant_dt_s,
        "log_rate_hz": log.log_rate_hz,
        "solver_status_codes": {"-1": "no solver", "0": "solved", "1": "iteration limit", "2": "failed"},
        "fallback_codes": {"0": "none", "1": "shifted previous plan", "2": "guidance law"},
    }


def _time_shares(log: FlightLog, solve_s: float) -> dict:
    """Where the CPU time went: plant, controller (of which the solver), the rest (loop and log).

    The solver's share divides its wall-clock solve times by the loop's CPU time (the two clocks
    agree for a single-threaded solve on an idle core; on a busy one the share is an upper bound,
    capped at the controller's share). All shares are 0 when no CPU time was measured.
    """
    cpu = log.cpu_time_s
    share = (lambda seconds: seconds / cpu) if cpu > 0 else (lambda seconds: 0.0)
    return {
        "plant_cpu_s": log.plant_cpu_s,
        "controller_cpu_s": log.controller_cpu_s,
        "plant_cpu_share": share(log.plant_cpu_s),
        "controller_cpu_share": share(log.controller_cpu_s),
        "solver_cpu_share": share(min(solve_s, log.controller_cpu_s)),
        "loop_cpu_share": share(max(cpu - log.plant_cpu_s - log.controller_cpu_s, 0.0)),
        # The real-time factor the loop could reach with a free controller and free logging.
        "plant_only_cpu_real_time_factor": log.duration_s / log.plant_cpu_s if log.plant_cpu_s > 0 else 0.0,
    }


def flight_csv_text(log: FlightLog, comment: str | None = None) -> str:
    """``flight.csv`` content: ``comment`` (a ``#`` line, if given), a header line, then one row per
    logged step (``%.10g``)."""
    table = np.column_stack([log.columns[name] for name in FLIGHT_COLUMNS])
    buffer = io.StringIO()
    if comment is not None:
        if not comment.startswith("#") or "\n" in comment:
            raise ValueError(f"a flight log's comment is one line starting with '#', got {comment[:40]!r}")
        buffer.write(comment + "\n")
    buffer.write(",".join(FLIGHT_COLUMNS) + "\n")
    np.savetxt(buffer, table, fmt="%.10g", delimiter=",")
    return buffer.getvalue()
