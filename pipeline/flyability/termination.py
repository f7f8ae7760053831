"""How a flight ended, decided once: the goal radius, the flight log's own record, and which
tracking summary belongs to which log (docs/flyability.md, "How the flight ended").

* :func:`goal_radius_m` -- the one goal rule: ``[flight] goal_radius_m``, or automatically
  ``max(3 x cruise speed x controller period, 2 % of the planned path's length)``. ``fly`` computes
  it from the plan it flies and records it in ``tracking.json`` and in the log's first line; ``check``
  and the batch read it back, so all three judge the same flight by the same radius.
* :func:`log_record` / :func:`read_log_record` -- that first line of ``flight.csv``, a comment:
  ``# flightworthy flight log: run_id=..., rows=..., goal_radius_m=...``.
* :func:`run_id` -- the run id: the first 16 hex digits of the SHA-256 of the logged times and
  positions as written (``%.10g``), so a log and a tracking summary are of one run exactly when both
  carry the id and the row count of the samples the log holds (a log cut short has fewer rows and
  another id).
* :func:`infer_termination` -- a log without its own summary ends ``goal_reached`` when its last
  sample is within the goal radius of the goal, else ``goal_not_reached``; the same with and without
  the plan (``check --path``).
"""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aircraft.types import Termination
from pipeline.config.scenario import automatic_goal_radius_m
from pipeline.errors import ConfigError

RECORD_PREFIX = "# flightworthy flight log:"
RECORD_READ_BYTES = 4096  # the record is one short line
TERMINATIONS = tuple(t.value for t in Termination)
GOAL_NOT_REACHED = "goal_not_reached"  # inferred from a log: its last sample is not within the goal radius
_FIELD = re.compile(r"\s*([a-z_]+)=([^,\s]+)\s*")


def goal_radius_m(scenario, *, cruise_speed_mps: float, length_m: float) -> float:
    """The goal radius of a flight of ``length_m`` (the planned path's length): the scenario's
    ``[flight] goal_radius_m``, or automatically ``max(3 V / rate_hz, 2 % of length_m)``."""
    if scenario.flight.goal_radius_m > 0:
        return float(scenario.flight.goal_radius_m)
    return automatic_goal_radius_m(cruise_speed_mps, scenario.controller.rate_hz, length_m)


def run_id(t_s, position_m) -> str:
    """The run id of logged samples (see the module docstring), from the values as a log reads back."""
    digest = hashlib.sha256()
    for column in (np.asarray(t_s, dtype="<f8"), *np.asarray(position_m, dtype="<f8").T):
        digest.update(np.ascontiguousarray(column).tobytes())
    return digest.hexdigest()[:16]


def written_values(values) -> np.ndarray:
    """``values`` as a ``%.10g`` log holds them (what :func:`run_id` of the log read back sees)."""
    array = np.asarray(values, dtype=float)
    return np.char.mod("%.10g", array).astype(float) if array.size else array


@dataclass(frozen=True)
class LogRecord:
    """What a log says of itself: its run id, its row count and the goal radius it was flown with."""

    run_id: str
    rows: int
    goal_radius_m: float

    def line(self) -> str:
        return f"{RECORD_PREFIX} run_id={self.run_id}, rows={self.rows}, goal_radius_m={self.goal_radius_m!r}"


def log_record(log_columns: Mapping[str, np.ndarray], goal_radius: float) -> LogRecord:
    """The record of a ``flight.csv`` of these columns (:data:`flight.log.FLIGHT_COLUMNS`), flown with ``goal_radius``."""
    t = written_values(log_columns["t_s"])
    position = np.column_stack([written_values(log_columns[k]) for k in ("x_m", "y_m", "z_m")]) if len(t) else np.zeros((0, 3))
    return LogRecord(run_id(t, position), len(t), float(goal_radius))


def read_log_record(path: str | Path) -> LogRecord | None:
    """The record of a log's first line, or None (another writer's log, a malformed record, a ULog)."""
    from pipeline.inputs import read_regular_head  # noqa: PLC0415 (the log was already found regular)

    try:
        head = read_regular_head(path, RECORD_READ_BYTES)
    except ConfigError:
        return None
    if head.startswith(b"\xef\xbb\xbf"):
        head = head[3:]
    line = head.split(b"\n", 1)[0].decode("utf-8", "replace").strip()
    if not line.startswith(RECORD_PREFIX):
        return None
    fields = {}
    for part in line[len(RECORD_PREFIX):].split(","):
        match = _FIELD.fullmatch(part)
        if match is None:
            return None
        fields[match.group(1)] = match.group(2)
    try:
        radius = float(fields["goal_radius_m"])
        record = LogRecord(fields["run_id"], int(fields["rows"]), radius)
    except (KeyError, ValueError):
        return None
    return record if math.isfinite(radius) and radius > 0 and record.rows >= 0 else None


def tracking_mismatch(tracking: Mapping, flown_run_id: str, rows: int) -> str | None:
    """Why ``tracking`` is not the summary of a log of ``rows`` samples with ``flown_run_id``, or None."""
    their_id, their_rows = tracking.get("run_id"), tracking.get("log_rows")
    if not isinstance(their_id, str) or not isinstance(their_rows, int) or isinstance(their_rows, bool):
        return "it has no run id and row count (written by `flightworthy fly`), so it cannot be matched to the log"
    if their_id != flown_run_id or their_rows != rows:
        return (f"it is the summary of run {their_id} ({their_rows} rows); the log holds run {flown_run_id} "
                f"({rows} rows)" + (": the log was cut short" if rows < their_rows else ""))
    return None


def termination_of(tracking: Mapping, file: str) -> str:
    """The termination a tracking summary records; ConfigError naming ``file`` if it is not one."""
    value = tracking.get("termination")
    if value not in TERMINATIONS:
        raise ConfigError(f"termination: expected one of {', '.join(TERMINATIONS)}, got {value!r:.60}", file=file, key="termination")
    return value


def recorded_radius_m(tracking: Mapping | None, record: LogRecord | None) -> float | None:
    """The goal radius a flight was flown with: its summary's, else its log's own record."""
    value = (tracking or {}).get("goal_radius_m")
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0:
        return float(value)
    return record.goal_radius_m if record is not None else None


def infer_termination(last_position_m, goal_m, radius_m: float) -> tuple[str, float]:
    """``(goal_reached | goal_not_reached, distance of the last sample to the goal in m)``."""
    distance_m = math.dist(tuple(float(v) for v in last_position_m), tuple(float(v) for v in goal_m))
    return (Termination.GOAL_REACHED.value if distance_m <= radius_m else GOAL_NOT_REACHED), distance_m
