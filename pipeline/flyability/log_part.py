"""The part of a flight log that ``check`` judges: the airborne part of a PX4 ULog, or the part the user names.

* ``--from-s A --to-s B`` (either or both): the samples with ``A <= t_s <= B`` (a ULog's times are
  seconds from the log's start, a CSV's its own ``t_s``);
* else a ULog: its airborne part (:attr:`pipeline.flyability.ulog.UlogFlight.airborne`: the land
  detector, else height above the take-off point and ground speed); a log with none is a parked
  vehicle, refused with the reason, not judged;
* else a CSV: the whole log (a simulator's log starts in the air).

A part in which the vehicle moves less than :data:`PARKED_EXTENT_M` is refused as parked too. The
judged part goes through the CSV reader's physics checks (time steps, jumps, repeated samples:
:func:`pipeline.flyability.trajectory.check_log_physics`). :class:`JudgedPart` says what was
judged; ``check`` prints it and the report records it (``judged_part``, docs/report-schema.md).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.config import bounds
from pipeline.errors import ConfigError
from pipeline.flyability.trajectory import MAX_LOG_TIME_S, OPTIONAL_COLUMNS, Trajectory, check_log_physics, read_flight_csv
from pipeline.inputs import regular_file

PARKED_EXTENT_M = 1.0  # a part whose positions all lie within 1 m of each other is a vehicle standing still


@dataclass(frozen=True)
class JudgedPart:
    """What of a log was judged: ``from_s`` to ``to_s`` (``samples`` of the log's ``of``), the log's own
    span, where the positions came from (``positions``) and how the part was chosen (``how``)."""

    from_s: float
    to_s: float
    samples: int
    of: int
    log_from_s: float
    log_to_s: float
    positions: str
    how: str

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def text(self) -> str:
        return (f"judged {self.from_s:.2f} to {self.to_s:.2f} s of the log's {self.log_from_s:.2f} to {self.log_to_s:.2f} s "
                f"({self.samples} of {self.of} samples): {self.how}; positions from {self.positions}")


def judged_part_text(record) -> str | None:
    """:meth:`JudgedPart.text` of a report's ``judged_part`` record (None without one)."""
    if not record:
        return None
    return JudgedPart(**{f.name: record[f.name] for f in dataclasses.fields(JudgedPart)}).text()


def read_log_part(path: str | Path, geo=None, *, from_s: float | None = None, to_s: float | None = None) -> tuple[Trajectory, JudgedPart]:
    """The judged part of the flight log at ``path`` (module docstring) and what it is; ConfigError naming
    the file (and ``--from-s``/``--to-s``) when there is nothing to judge."""
    name = str(path)
    _check_bounds(from_s, to_s)
    regular_file(path, what="a flight log")  # a FIFO or a device would block a reader forever
    if Path(path).suffix.lower() == ".ulg":
        from pipeline.flyability.ulog import read_ulog_flight  # noqa: PLC0415 (pyulog only for ULogs)

        flight = read_ulog_flight(path, geo)
        whole, sample, positions, span = flight.trajectory, flight.sample, flight.topic, flight.log_span_s
        if from_s is None and to_s is None:
            if flight.airborne is None:
                raise ConfigError(f"a parked vehicle, not a flight: {flight.airborne_how}; nothing to judge "
                                  "(--from-s/--to-s name a part to judge anyway)", file=name, key="from_s")
            (from_s, to_s), how = flight.airborne, flight.airborne_how
        else:
            how = "the part named by --from-s/--to-s"
    else:
        whole = read_flight_csv(path)
        sample = np.arange(2, len(whole) + 2)  # the CSV's data rows, the header being row 1 (a guide for messages)
        positions, span = "the log's x_m, y_m, z_m", (float(whole.t_s[0]), float(whole.t_s[-1]))
        how = "the part named by --from-s/--to-s" if (from_s is not None or to_s is not None) else "the whole log"
    low = span[0] if from_s is None else from_s
    high = span[1] if to_s is None else to_s
    keep = np.flatnonzero((whole.t_s >= low) & (whole.t_s <= high))
    if keep.size < bounds.MIN_LOG_SAMPLES:
        raise ConfigError(f"{low:.2f} to {high:.2f} s holds {keep.size} sample(s) of the log's {len(whole)} "
                          f"({whole.t_s[0]:.2f} to {whole.t_s[-1]:.2f} s); at least {bounds.MIN_LOG_SAMPLES} are needed",
                          file=name, key="from_s")
    part = _samples(whole, keep)
    extent_m = float(np.max(np.ptp(part.position_m, axis=0)))
    if extent_m < PARKED_EXTENT_M:
        raise ConfigError(f"a parked vehicle, not a flight: from {low:.2f} to {high:.2f} s its positions lie within "
                          f"{extent_m:.2f} m of each other; nothing to judge", file=name, key="from_s")
    p = part.position_m
    check_log_physics({"t_s": part.t_s, "x_m": p[:, 0], "y_m": p[:, 1], "z_m": p[:, 2]}, sample[keep], name)
    return part, JudgedPart(float(low), float(high), int(keep.size), len(whole), float(span[0]), float(span[1]), positions, how)


def _check_bounds(from_s: float | None, to_s: float | None) -> None:
    for key, value in (("from_s", from_s), ("to_s", to_s)):
        if value is not None and not (math.isfinite(value) and abs(value) <= MAX_LOG_TIME_S):
            raise ConfigError(f"--{key.replace('_', '-')} must be a finite time in seconds, got {value!r}", key=key)
    if from_s is not None and to_s is not None and not from_s < to_s:
        raise ConfigError(f"--from-s ({from_s:g} s) must be before --to-s ({to_s:g} s)", key="from_s")


def _samples(trajectory: Trajectory, keep: np.ndarray) -> Trajectory:
    """``trajectory`` at the samples ``keep`` (every per-sample column with them)."""
    columns = ("velocity_mps", "acceleration_mps2", *OPTIONAL_COLUMNS)
    return dataclasses.replace(trajectory, t_s=trajectory.t_s[keep], position_m=trajectory.position_m[keep],
                               **{c: getattr(trajectory, c)[keep] for c in columns if getattr(trajectory, c) is not None})
