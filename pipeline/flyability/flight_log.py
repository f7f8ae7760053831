"""A flight log by its suffix: a PX4 ULog (:mod:`pipeline.flyability.ulog`, pyulog imported only for one)
or a CSV (:mod:`pipeline.flyability.trajectory`)."""

from __future__ import annotations

from pathlib import Path

from pipeline.flyability.trajectory import Trajectory, read_flight_csv
from pipeline.flyability.ulog import read_ulog


def read_flight_log(path: str | Path, geo=None) -> Trajectory:
    """A flight log by its suffix: a PX4 ULog (``.ulg``, in the frame of ``geo``) or a CSV (:func:`read_flight_csv`)."""
    if Path(path).suffix.lower() == ".ulg":
        return read_ulog(path, geo)
    return read_flight_csv(path)
