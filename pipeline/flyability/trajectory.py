"""Time-stamped trajectories for the flyability checker: a flown ``flight.csv`` or a planned path.

A :class:`Trajectory` is what :func:`pipeline.flyability.checker.check` judges. It comes from

* :func:`read_flight_csv` -- a flight log with at least ``t_s, x_m, y_m, z_m`` (docs/report-schema.md lists the
  full column set our own logs carry; a CSV from another simulator needs only these four, plus
  ``vx_mps, vy_mps, vz_mps`` if it has them). Malformed files raise :class:`ConfigError` naming the
  file, the column and the (1-based, header = row 1) row;
* :func:`trajectory_from_path` -- a planned path flown at constant speed: time is arc length over
  speed. When the spline's derivatives are known the velocity and acceleration are exact
  (``v = V T``, ``a = V^2 d^2r/ds^2``), so the planned check uses no numerical differentiation.

:func:`plan_deviation_m` measures how far flown positions are from a planned polyline, for logs
that do not carry the flight's own cross-track columns.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flightworthy.arrays import readonly
from flightworthy.protocols import Terrain
from pipeline.config import bounds
from pipeline.errors import ConfigError
from pipeline.inputs import read_regular_bytes
from planners.geometry import cumulative_arc_length
from planners.path import BSplineBasis, SplineBasis
from planners.wind import air_kinematics

REQUIRED_COLUMNS = ("t_s", "x_m", "y_m", "z_m")
VELOCITY_COLUMNS = ("vx_mps", "vy_mps", "vz_mps")
OPTIONAL_COLUMNS = ("terrain_m", "cross_track_m", "lateral_cross_track_m", "vertical_cross_track_m",
                    "roll_rad", "pitch_rad", "yaw_rad", "airspeed_mps", "wind_x_mps", "wind_y_mps", "wind_z_mps")


def _readonly(array) -> np.ndarray | None:
    return None if array is None else readonly(array)


@dataclass(frozen=True)
class Trajectory:
    """Samples of a trajectory at strictly increasing times ``t_s`` (N,).

    ``position_m`` (N, 3) ENU; optional ``velocity_mps`` (N, 3) (logged or exact),
    ``acceleration_mps2`` (N, 3) (exact, planned paths only), ``terrain_m`` (N,) (terrain height
    the simulator saw), ``cross_track_m`` (N,) (the distance to the reference path) and its
    signed ``lateral_`` and ``vertical_`` parts, the attitude ``roll_rad``, ``pitch_rad``,
    ``yaw_rad`` and ``airspeed_mps`` (N,) when the log has them;
    ``source_file`` names the CSV it was read from, if any.
    """

    t_s: np.ndarray
    position_m: np.ndarray
    velocity_mps: np.ndarray | None = None
    acceleration_mps2: np.ndarray | None = None
    terrain_m: np.ndarray | None = None
    cross_track_m: np.ndarray | None = None
    lateral_cross_track_m: np.ndarray | None = None
    vertical_cross_track_m: np.ndarray | None = None
    roll_rad: np.ndarray | None = None
    pitch_rad: np.ndarray | None = None
    yaw_rad: np.ndarray | None = None
    airspeed_mps: np.ndarray | None = None
    wind_x_mps: np.ndarray | None = None  # the air mass's velocity at each sample (turbulence included), if logged
    wind_y_mps: np.ndarray | None = None
    wind_z_mps: np.ndarray | None = None
    source_file: str | None = None

    def __post_init__(self) -> None:
        t = _readonly(self.t_s)
        position = _readonly(self.position_m)
        n = len(t)
        if t.ndim != 1 or position.shape != (n, 3):
            raise ValueError(f"t_s must be (N,) and position_m (N, 3); got {t.shape} and {position.shape}")
        if n >= 2 and np.any(np.diff(t) <= 0):
            raise ValueError("t_s must be strictly increasing")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "position_m", position)
        for name, shape in (("velocity_mps", (n, 3)), ("acceleration_mps2", (n, 3)),
                            *((column, (n,)) for column in OPTIONAL_COLUMNS)):
            value = _readonly(getattr(self, name))
            if value is not None and value.shape != shape:
                raise ValueError(f"{name} must have shape {shape}, got {value.shape}")
            object.__setattr__(self, name, value)

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0]) if len(self.t_s) else 0.0

    @property
    def length_m(self) -> float:
        return float(cumulative_arc_length(self.position_m)[-1]) if len(self.t_s) else 0.0

    def __len__(self) -> int:
        return len(self.t_s)


# ----------------------------------------------------------------------------------------------
# flight.csv


def read_flight_csv(path: str | Path) -> Trajectory:
    """Read a flight log into a :class:`Trajectory`, validating every cell.

    Raises :class:`ConfigError` (file, column and line named; lines count from 1 and include
    comment lines) on: a missing, unreadable or too large file; no header or too few data rows
    (:data:`bounds.MIN_LOG_SAMPLES`, at most :data:`bounds.MAX_LOG_ROWS`); a missing or repeated
    column; a cell that is not a plain ASCII decimal number (no ``_``, ``nan``, ``inf``, hex,
    non-ASCII digits; every column, used or not) or not finite; a row with another number of
    cells than the header; times that do not strictly increase, steps outside
    [:data:`bounds.MIN_LOG_STEP_S`, :data:`bounds.MAX_LOG_STEP_S`] or a span over
    :data:`bounds.MAX_LOG_SPAN_S`; positions beyond :data:`bounds.MAX_COORDINATE_M`, and a
    jump between two samples faster than :data:`bounds.MAX_GROUND_SPEED_MPS` (not the trajectory
    of an aircraft: a corrupted log or another unit). The numbers are parsed by numpy's C reader
    after one byte scan, so a 10^6-row log takes seconds and memory proportional to its size.
    """
    path = Path(path)
    name = str(path)
    header_line, block, data_numbers, skip = _log_lines(path, name)
    header = _header(header_line, name)
    rows = len(data_numbers)
    if not rows:
        raise ConfigError("flight log has a header but no data rows", file=name)
    if rows < bounds.MIN_LOG_SAMPLES:
        raise ConfigError(f"flight log has {rows} data row(s); at least {bounds.MIN_LOG_SAMPLES} are needed "
                          "(a trajectory has a time step)", file=name)
    if rows > bounds.MAX_LOG_ROWS:
        raise ConfigError(f"flight log has {rows} data rows, more than {bounds.MAX_LOG_ROWS}", file=name)
    present_velocity = [c for c in VELOCITY_COLUMNS if c in header]
    if present_velocity and len(present_velocity) != 3:
        absent = [c for c in VELOCITY_COLUMNS if c not in header]
        raise ConfigError(f"velocity columns incomplete: missing {', '.join(absent)}", file=name, key=absent[0])
    wanted = list(REQUIRED_COLUMNS) + present_velocity + [c for c in OPTIONAL_COLUMNS if c in header]
    _scan(block, data_numbers, header, name)
    # numpy reads the file itself when the data are its lines after the header (memory: the columns)
    source = (path, skip) if skip is not None else block.decode("ascii").splitlines()
    del block
    values = _parse_columns(source, data_numbers, header, wanted, name)
    check_log_physics(values, data_numbers, name)
    velocity = np.column_stack([values[c] for c in VELOCITY_COLUMNS]) if present_velocity else None
    return Trajectory(
        t_s=values["t_s"],
        position_m=np.column_stack([values["x_m"], values["y_m"], values["z_m"]]),
        velocity_mps=velocity,
        **{column: values.get(column) for column in OPTIONAL_COLUMNS},
        source_file=name,
    )


def _log_lines(path: Path, name: str) -> tuple[bytes, bytes, np.ndarray, int | None]:
    """The header line, the data block (bytes; blank and ``#`` comment lines dropped), the 1-based
    file line number of each data row, and how many lines come before the data when the block is
    the file's lines after them (the leading ``#`` lines, such as the log's own record, and the
    header), else None."""
    # a regular file only (a FIFO would block forever), at most MAX_LOG_BYTES (MAX_LOG_ROWS rows)
    raw = read_regular_bytes(path, max_bytes=MAX_LOG_BYTES, what="a flight log (CSV)")
    if raw.startswith(b"\xef\xbb\xbf"):  # a UTF-8 byte-order mark
        raw = raw[3:]
    if raw[-1:].isspace():
        raw = raw.rstrip()
    start, lead = 0, 0
    while raw.startswith(b"#", start):  # leading comment lines (our logs' record): skipped without a copy
        end = raw.find(b"\n", start)
        start, lead = (len(raw) if end < 0 else end + 1), lead + 1
    gaps = any(raw.find(mark, start) >= 0 for mark in (b"#", b"\n\n", b"\n\r", b"\n ", b"\n\t")) or raw[start:start + 1].isspace()
    if gaps:  # the rare log with comments, blank lines or lines that start blank: line by line
        kept = [(i + 1, line) for i, line in enumerate(raw.split(b"\n")) if line.strip() and not line.lstrip().startswith(b"#")]
        if not kept:
            raise ConfigError("empty flight log (expected a header row and data rows)", file=name)
        numbers, lines = zip(*kept)
        return lines[0], b"\n".join(lines[1:]), np.asarray(numbers[1:], dtype=np.int64), None
    if start >= len(raw):
        raise ConfigError("empty flight log (expected a header row and data rows)", file=name)
    end = raw.find(b"\n", start)
    header, block = (raw[start:], b"") if end < 0 else (raw[start:end], raw[end + 1:])
    del raw
    rows = block.count(b"\n") + 1 if block else 0
    return header, block, np.arange(lead + 2, lead + rows + 2, dtype=np.int64), lead + 1


def _header(line: bytes, name: str) -> list[str]:
    try:
        text = line.decode("utf-8")
        header = [cell.strip() for cell in next(csv.reader([text], strict=True))]
    except (UnicodeDecodeError, csv.Error, StopIteration) as error:
        raise ConfigError(f"unreadable header ({error})", file=name) from None
    missing = [column for column in REQUIRED_COLUMNS if column not in header]
    if missing:
        shown = ", ".join(header)
        raise ConfigError(f"missing required column(s) {', '.join(missing)} (header has: {shown[:200]})", file=name, key=missing[0])
    seen: dict[str, int] = {}
    for j, column in enumerate(header):
        if column in seen:
            raise ConfigError(f"header: column {column!r} appears twice (columns {seen[column] + 1} and {j + 1}); "
                              "which one holds the data is ambiguous", file=name, key=column)
        seen[column] = j
    return header


def _scan(block: bytes, numbers: np.ndarray, header: list[str], name: str) -> None:
    """One pass over the bytes: nothing but digits, signs, points, exponents, commas and spaces (so no
    ``_``, ``nan``, ``inf``, hex or non-ASCII digits), and as many cells in each row as in the header.

    Memory: the bad bytes (``bytes.translate`` deletes the allowed ones) and two bytes per byte for
    the row lengths (``np.add.reduceat`` in uint16; the total count of commas guards the wrap-around)."""
    leftover = block.translate(None, _NUMERIC_BYTES)
    if leftover:
        offset = block.find(leftover[:1])  # the first bad byte: its first occurrence
        row = block.count(b"\n", 0, offset)
        line_start = block.rfind(b"\n", 0, offset) + 1
        line_end = block.find(b"\n", offset)
        line = block[line_start: line_end if line_end >= 0 else len(block)]
        column = header[min(line.count(b",", 0, offset - line_start), len(header) - 1)]
        raise ConfigError(f"column {column}, row {numbers[row]}: {_cell_at(line, offset - line_start)!r} is not a number "
                          "(expected plain ASCII decimal digits, e.g. 12.5 or -3e2)", file=name, key=column)
    if len(header) >= 2**16:
        raise ConfigError(f"the header has {len(header)} columns, more than {2**16 - 1}", file=name)
    data = np.frombuffer(block, dtype=np.uint8)
    marks = np.equal(data, ord("\n"))
    starts = np.concatenate([[0], np.flatnonzero(marks) + 1])
    np.equal(data, ord(","), out=marks)
    cells = np.add.reduceat(marks.view(np.uint8), starts, dtype=np.uint16).astype(np.int64) + 1 if len(data) else np.zeros(0, np.int64)
    del marks
    wrong = np.flatnonzero(cells != len(header))
    if not wrong.size and block.count(b",") != len(starts) * (len(header) - 1):
        # a row of 65536 more cells wrapped around: find it line by line
        wrong = [next(i for i, line in enumerate(block.split(b"\n")) if line.count(b",") != len(header) - 1)]
        cells = {wrong[0]: block.split(b"\n")[wrong[0]].count(b",") + 1}
    if len(wrong):
        r = int(wrong[0])
        count = int(cells[r])
        raise ConfigError(f"column {_column_after(header, count)}, row {numbers[r]}: row has {count} cells, expected {len(header)}",
                          file=name, key=_column_after(header, count))


def _parse_columns(source, numbers: np.ndarray, header: list[str], wanted: list[str], name: str) -> dict[str, np.ndarray]:
    """The wanted columns of the scanned data (``source``: ``(the file, lines before the data)``, or the
    data lines) as float arrays. numpy's C reader converts only those columns (the others passed the
    byte scan) and refuses malformed numbers (``1e``, ``1.2.3``, empty cells)."""
    index = [header.index(column) for column in wanted]
    source, skip = source if isinstance(source, tuple) else (source, 0)
    try:  # latin-1 decodes any byte: the header (skipped) may be UTF-8, the data are ASCII
        table = np.loadtxt(source, delimiter=",", dtype=float, ndmin=2, usecols=index, comments=None, skiprows=skip,
                           encoding="latin-1")
    except ValueError as error:
        raise _cell_error(str(error), numbers, header, name) from None
    if table.shape[0] != len(numbers):  # blank lines were dropped, so loadtxt skips nothing: a guard
        raise ConfigError(f"read {table.shape[0]} rows of {len(numbers)}", file=name)
    out = {column: np.ascontiguousarray(table[:, k]) for k, column in enumerate(wanted)}
    del table
    check_log_values(out, numbers, name)
    return out


_NUMERIC_BYTES = b"0123456789eE+-.,\r \t\n"  # numbers, commas and spaces only
MAX_LOG_BYTES = bounds.MAX_LOG_ROWS * 400  # 26 columns of 15 characters
MAX_LOG_TIME_S = 1e10  # a Unix time stamp in seconds (3e2 years), finer than MIN_LOG_STEP_S in float64
_LOADTXT_CELL = re.compile(r"could not convert string '(.*)' to float64 at row (\d+), column (\d+)")
_LOADTXT_COLUMNS = re.compile(r"number of columns changed from (\d+) to (\d+) at row (\d+)")


def _cell_at(line: bytes, offset: int) -> str:
    start = line.rfind(b",", 0, offset) + 1
    stop = line.find(b",", offset)
    cell = line[start: stop if stop >= 0 else len(line)].strip()
    return cell.decode("utf-8", "replace")[:40]


def _column_after(header: list[str], cells: int) -> str:
    """The column a short row lacks first, or the last one of a long row."""
    return header[min(cells, len(header) - 1)]


def _cell_error(message: str, numbers: np.ndarray, header: list[str], name: str) -> ConfigError:
    """numpy's message about a cell or a row, in the file's terms (column name, file line)."""
    def line(row: int) -> int:
        return int(numbers[row]) if 0 <= row < len(numbers) else row + 2

    found = _LOADTXT_CELL.search(message)
    if found is not None:
        cell, row, column = found.group(1), int(found.group(2)), int(found.group(3))
        column_name = header[column - 1] if 0 < column <= len(header) else f"#{column}"
        return ConfigError(f"column {column_name}, row {line(row)}: {cell[:40]!r} is not a number", file=name, key=column_name)
    found = _LOADTXT_COLUMNS.search(message)
    if found is not None:
        cells, row = int(found.group(2)), int(found.group(3))
        column_name = _column_after(header, cells)
        # numpy counts rows from 1 here, from 0 in its cell messages
        return ConfigError(f"column {column_name}, row {line(row - 1)}: row has {cells} cells, expected {len(header)}",
                           file=name, key=column_name)
    return ConfigError(f"not a table of numbers: {message}", file=name)


def _plain(value: float) -> str:
    """A number as a message shows it: ``12.5``, not ``np.float64(12.5)``."""
    return repr(float(value))  # the shortest text that reads back as the same number


def check_log_values(values: dict[str, np.ndarray], numbers: np.ndarray, name: str, labels: dict[str, str] | None = None) -> None:
    """Every value finite and bounded: times within :data:`MAX_LOG_TIME_S`, every other column (positions,
    velocities, ...) within :data:`bounds.MAX_COORDINATE_M`. ``labels`` names a column as its source
    calls it (a ULog's ``vehicle_global_position.alt`` for ``z_m``). Every flight-log reader goes through it."""
    for column, column_values in values.items():
        limit = MAX_LOG_TIME_S if column == "t_s" else bounds.MAX_COORDINATE_M
        beyond = np.flatnonzero(~(np.abs(column_values) <= limit))
        if beyond.size:
            r = int(beyond[0])
            what = "is not finite" if not math.isfinite(column_values[r]) else f"is beyond +-{limit:g}"
            shown = (labels or {}).get(column, column)
            raise ConfigError(f"column {shown}, row {numbers[r]}: {_plain(column_values[r])} {what}", file=name, key=shown)


def check_log_physics(values: dict[str, np.ndarray], numbers: np.ndarray, name: str) -> None:
    """Finite, bounded values (:func:`check_log_values`); time strictly increasing in bounded steps over
    a bounded span; no jump faster than an aircraft flies; no sample repeating the previous one's
    position (a stalled sensor or a duplicated row: no aircraft in flight stands still).

    ``values`` holds ``t_s``, ``x_m``, ``y_m``, ``z_m`` (and may hold more columns, checked for their
    bounds); ``numbers`` the row (or sample) number of each, for the messages. Every flight-log reader
    (CSV, ULog) goes through it.
    """
    check_log_values(values, numbers, name)
    t = values["t_s"]
    steps = np.diff(t)
    bad = np.flatnonzero(~(steps > 0))
    if bad.size:
        i = int(bad[0]) + 1  # index of the data row whose time does not increase
        raise ConfigError(f"column t_s, row {numbers[i]}: time {_plain(t[i])} does not increase "
                          f"(previous row has {_plain(t[i - 1])})", file=name, key="t_s")
    for bad, what in ((np.flatnonzero(steps < bounds.MIN_LOG_STEP_S), f"less than {bounds.MIN_LOG_STEP_S:g} s"),
                      (np.flatnonzero(steps > bounds.MAX_LOG_STEP_S), f"more than {bounds.MAX_LOG_STEP_S:g} s")):
        if bad.size:
            i = int(bad[0]) + 1
            raise ConfigError(f"column t_s, row {numbers[i]}: time step {steps[i - 1]:.4g} s after {_plain(t[i - 1])} s "
                              f"is {what} (the log's step must be in [{bounds.MIN_LOG_STEP_S:g}, {bounds.MAX_LOG_STEP_S:g}] s)",
                              file=name, key="t_s")
    span = float(t[-1] - t[0])
    if span > bounds.MAX_LOG_SPAN_S:
        raise ConfigError(f"column t_s: the log spans {_plain(span)} s, more than {bounds.MAX_LOG_SPAN_S:g} s", file=name, key="t_s")
    position = np.column_stack([values["x_m"], values["y_m"], values["z_m"]])
    moved = np.linalg.norm(np.diff(position, axis=0), axis=1)
    still = np.flatnonzero(moved == 0.0)
    if still.size:
        i = int(still[0]) + 1
        raise ConfigError(f"row {numbers[i]}: the position ({_plain(position[i, 0])}, {_plain(position[i, 1])}, "
                          f"{_plain(position[i, 2])}) repeats row {numbers[i - 1]}'s {steps[i - 1]:.4g} s later "
                          "(a stalled sensor or a duplicated sample: an aircraft in flight does not stand still)",
                          file=name, key="x_m")
    speed = moved / steps
    fast = np.flatnonzero(speed > bounds.MAX_GROUND_SPEED_MPS)
    if fast.size:
        i = int(fast[0]) + 1
        jump = float(np.linalg.norm(position[i] - position[i - 1]))
        raise ConfigError(f"row {numbers[i]}: the position jumps {jump:.1f} m in {steps[i - 1]:.4g} s "
                          f"({speed[i - 1]:.0f} m/s, faster than any aircraft here flies: "
                          f"{bounds.MAX_GROUND_SPEED_MPS:g} m/s); not a physical trajectory (a corrupted log, or not in metres)",
                          file=name, key="x_m")


def check_terrain_column(trajectory: Trajectory, terrain: Terrain, *, file: str | None = None) -> None:
    """ConfigError when the log's ``terrain_m`` disagrees with ``terrain`` (the scenario's) under the
    flown positions by more than :data:`bounds.MIN_TERRAIN_TOLERANCE_M` or
    :data:`bounds.TERRAIN_TOLERANCE_FRACTION` of the terrain's relief: the log was flown over other terrain."""
    if trajectory.terrain_m is None or len(trajectory) == 0:
        return
    p = trajectory.position_m
    expected = np.asarray(terrain.height(p[:, 0], p[:, 1]), dtype=float)
    relief_m = float(np.ptp(expected)) if len(expected) else 0.0
    tolerance_m = max(bounds.MIN_TERRAIN_TOLERANCE_M, bounds.TERRAIN_TOLERANCE_FRACTION * relief_m)
    off = np.abs(trajectory.terrain_m - expected)
    worst = int(np.argmax(off))
    if off[worst] > tolerance_m:
        count = int(np.count_nonzero(off > tolerance_m))
        raise ConfigError(f"column terrain_m: the log's terrain {_plain(trajectory.terrain_m[worst])} m at "
                          f"({p[worst, 0]:.1f}, {p[worst, 1]:.1f}) differs from the scenario's {expected[worst]:.1f} m by "
                          f"{off[worst]:.1f} m ({count} of {len(off)} samples beyond {tolerance_m:.1f} m): "
                          "the log was flown over other terrain", file=file or trajectory.source_file, key="terrain_m")


# ----------------------------------------------------------------------------------------------
# planned path


def trajectory_from_path(
    samples_m,
    speed_mps: float,
    *,
    d1_m=None,
    d2_m=None,
    wind_mps=None,
) -> Trajectory:
    """A planned path flown at constant ``speed_mps``: ``t = s / V`` with ``s`` the arc length.

    ``d1_m`` and ``d2_m`` are the derivatives of the samples with respect to the spline parameter
    (:class:`planners.path.Path` has them). With them the velocity and acceleration are exact:
    ``T = d1/|d1|``, ``d^2r/ds^2 = (d2 - (d2.T) T) / |d1|^2``, ``v = V T``, ``a = V^2 d^2r/ds^2``, so
    ``|v x a| / |v|^3`` is the spline's own curvature at each sample, the quantity the paper's
    fitness penalizes. Without them, an interpolating cubic spline over arc length supplies the
    derivatives analytically.

    ``wind_mps`` (a steady wind, ENU): ``speed_mps`` is then the airspeed; each sample is flown at the
    ground speed the wind triangle gives along the path (:mod:`planners.wind`), ``t`` is the integral of
    ``ds / V_g``, and the velocity and acceleration are the ground's (exact, from the same derivatives).
    """
    points = np.asarray(samples_m, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 2:
        raise ValueError(f"samples_m must be (n >= 2, 3), got {points.shape}")
    if not (speed_mps > 0 and math.isfinite(speed_mps)):
        raise ValueError(f"speed_mps must be positive, got {speed_mps}")
    s = cumulative_arc_length(points)
    keep = np.concatenate([[True], np.diff(s) > 0])  # drop repeated samples (zero-length segments)
    if d1_m is None or d2_m is None:
        d1, d2 = _arc_length_spline_derivatives(points[keep], s[keep])
    else:
        d1 = np.asarray(d1_m, dtype=float)[keep]
        d2 = np.asarray(d2_m, dtype=float)[keep]
    points, s = points[keep], s[keep]
    if wind_mps is not None and np.any(np.asarray(wind_mps, float) != 0.0):
        return _through_wind(points, s, d1, d2, speed_mps, np.asarray(wind_mps, float))
    speed_u = np.linalg.norm(d1, axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        tangent = d1 / speed_u
        along = np.sum(d2 * tangent, axis=-1, keepdims=True)
        d2r_ds2 = (d2 - along * tangent) / speed_u**2
    return Trajectory(
        t_s=s / speed_mps,
        position_m=points,
        velocity_mps=speed_mps * tangent,
        acceleration_mps2=speed_mps**2 * d2r_ds2,
    )


def _through_wind(points: np.ndarray, s: np.ndarray, d1: np.ndarray, d2: np.ndarray, airspeed_mps: float,
                  wind_mps: np.ndarray) -> Trajectory:
    if float(np.hypot(wind_mps[0], wind_mps[1])) >= airspeed_mps:
        raise ValueError(f"a wind of {float(np.linalg.norm(wind_mps)):.1f} m/s is not slower than the airspeed "
                         f"{airspeed_mps:.1f} m/s: the path cannot be flown over the ground")
    v_air, a_ground, ground_speed = air_kinematics(tuple(d1.T), tuple(d2.T), tuple(wind_mps), airspeed_mps)
    ground_speed = np.asarray(ground_speed, float)
    step_s = np.diff(s) / (0.5 * (ground_speed[1:] + ground_speed[:-1]))
    velocity = np.column_stack(v_air) + wind_mps
    return Trajectory(
        t_s=np.concatenate([[0.0], np.cumsum(step_s)]),
        position_m=points,
        velocity_mps=velocity,
        acceleration_mps2=np.column_stack(a_ground),
    )


def _arc_length_spline_derivatives(points: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    from scipy.interpolate import CubicSpline  # noqa: PLC0415 (scipy.interpolate costs start-up time)

    if len(points) < 3:
        d1 = np.repeat((points[-1] - points[0])[None, :] / max(s[-1], 1e-12), len(points), axis=0)
        return d1, np.zeros_like(points)
    spline = CubicSpline(s, points, axis=0, bc_type="not-a-knot")
    return spline(s, 1), spline(s, 2)


def trajectory_from_flight_log(log) -> Trajectory:
    """The :class:`Trajectory` of a :class:`flight.log.FlightLog` (its ``columns`` mapping).

    Rows whose time does not advance (a final state logged at the time of the last row) are
    dropped, keeping the later one.
    """
    c = log.columns
    t = np.asarray(c["t_s"], dtype=float)
    keep = np.concatenate([np.diff(t) > 0, [True]])
    def pick(*names):
        return np.column_stack([np.asarray(c[n], float)[keep] for n in names])

    def optional(name):
        return np.asarray(c[name], float)[keep] if name in c else None

    return Trajectory(
        t_s=t[keep],
        position_m=pick("x_m", "y_m", "z_m"),
        velocity_mps=pick(*VELOCITY_COLUMNS) if all(n in c for n in VELOCITY_COLUMNS) else None,
        **{column: optional(column) for column in OPTIONAL_COLUMNS},
    )


def planned_trajectory(waypoints_m, samples_m, speed_mps: float, *, wind_mps=None) -> Trajectory:
    """The planned path of ``path.json`` at ``speed_mps`` (through ``wind_mps`` when given), with exact
    spline derivatives if possible.

    ``samples_m`` are samples at uniform parameter of the not-a-knot spline through ``waypoints_m``
    (:class:`planners.path.SplineBasis`, a planner's path) or of the B-spline with those control
    points (:class:`planners.path.BSplineBasis`, a refined path); when rebuilding either reproduces the
    samples (to 1e-6 m) its analytic derivatives are used, otherwise an arc-length spline through the samples.
    """
    samples = np.asarray(samples_m, dtype=float)
    d1 = d2 = None
    if waypoints_m is not None:
        waypoints = np.asarray(waypoints_m, dtype=float)
        if waypoints.ndim == 2 and waypoints.shape[1] == 3 and len(waypoints) >= 2 and len(samples) >= 3:
            kinds = (SplineBasis, BSplineBasis) if len(waypoints) >= 4 else (SplineBasis,)
            for kind in kinds:
                basis = kind(len(waypoints) - 2, len(samples))
                if np.allclose(basis.B0 @ waypoints, samples, rtol=0.0, atol=1e-6):
                    d1, d2 = basis.B1 @ waypoints, basis.B2 @ waypoints
                    break
    return trajectory_from_path(samples, speed_mps, d1_m=d1, d2_m=d2, wind_mps=wind_mps)


# ----------------------------------------------------------------------------------------------
# distance from the plan


def plan_deviation_m(position_m, path_m, *, spacing_m: float = 0.5, max_points: int = 200_000) -> tuple[np.ndarray, np.ndarray]:
    """Absolute lateral and vertical distance (N,) of each position (N, 3) from the polyline ``path_m`` (M, 3).

    Each position is projected onto its nearest point of the polyline (3-D distance, as the
    flight's own projection in :meth:`flight.reference.Reference.project` does); lateral is the
    horizontal offset from that point across the path's direction there (along-track offsets,
    e.g. beyond the goal, are not lateral), vertical the altitude difference there. Logged
    ``lateral_cross_track_m`` / ``vertical_cross_track_m`` are the same quantities, signed.

    Vectorized for long logs (10^5 samples): the polyline is subdivided every ``spacing_m`` (coarser
    if that would exceed ``max_points`` points), a k-d tree finds each position's nearest vertex and
    the two segments beside it are projected on; the distance found is within ``spacing_m / 2`` of
    the exact one.
    """
    from scipy.spatial import cKDTree  # noqa: PLC0415 (scipy.spatial costs start-up time)

    p = np.asarray(position_m, dtype=float)
    dense = _subdivided(np.asarray(path_m, dtype=float), spacing_m, max_points)
    if len(dense) == 1:
        e = p - dense[0]
        return np.hypot(e[:, 0], e[:, 1]), np.abs(e[:, 2])
    _, nearest = cKDTree(dense).query(p)
    before = _segment_foot(p, dense, np.clip(nearest - 1, 0, len(dense) - 2))
    after = _segment_foot(p, dense, np.clip(nearest, 0, len(dense) - 2))
    first = (before[0] <= after[0])[:, None]
    offset = np.where(first, before[1], after[1])
    direction = np.where(first, before[2], after[2])
    return _lateral_m(offset, direction), np.abs(offset[:, 2])


def _subdivided(path: np.ndarray, spacing_m: float, max_points: int) -> np.ndarray:
    """The polyline's vertices with points added every ``spacing_m`` (repeated vertices dropped)."""
    if path.ndim != 2 or path.shape[1] != 3 or len(path) < 1:
        raise ValueError(f"path_m must be (M >= 1, 3), got {path.shape}")
    step = np.diff(path, axis=0)
    length = np.linalg.norm(step, axis=1)
    keep = length > 0
    if not keep.any():
        return path[:1]
    start, step, length = path[:-1][keep], step[keep], length[keep]
    spacing = max(spacing_m, float(length.sum()) / max_points)
    pieces = np.maximum(1, np.ceil(length / spacing).astype(int))
    segment = np.repeat(np.arange(len(start)), pieces)
    fraction = (np.arange(len(segment)) - np.repeat(np.cumsum(pieces) - pieces, pieces)) / pieces[segment]
    points = start[segment] + fraction[:, None] * step[segment]
    return np.vstack([points, start[-1] + step[-1]])


def _segment_foot(p: np.ndarray, vertices: np.ndarray, segment: np.ndarray):
    """Squared distance, offset ``p - foot`` and direction of each ``p`` to its segment ``segment``."""
    a = vertices[segment]
    s = vertices[segment + 1] - a
    along = np.clip(np.einsum("ij,ij->i", p - a, s) / np.einsum("ij,ij->i", s, s), 0.0, 1.0)
    offset = p - (a + along[:, None] * s)
    return np.einsum("ij,ij->i", offset, offset), offset, s


def _lateral_m(offset: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Horizontal offset across the horizontal direction; the whole horizontal offset on a vertical segment."""
    horizontal = np.hypot(direction[:, 0], direction[:, 1])
    across = np.abs(direction[:, 0] * offset[:, 1] - direction[:, 1] * offset[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(horizontal > 1e-9, across / horizontal, np.hypot(offset[:, 0], offset[:, 1]))
