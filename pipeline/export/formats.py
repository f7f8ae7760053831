"""The export formats, one row each: name -> the file it is written to beside a run's outputs, the input it
needs and its writer (:class:`ExportFormat`). Imports nothing heavy (the CLI's help lists the names).

A writer takes a :class:`pipeline.export.writer.ExportInput` (the scenario, its frame on Earth, the
plan, the flown track, the checked mission) and returns the file's text; it is named
``"package.module:function"`` and imported when a file is written. Adding a format is one row here
and its writer (docs/architecture.md, "Where to change things"); :func:`registered` adds one for a while.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass

PLAN, FLIGHT, EITHER = "plan", "flight", "either"  # what a format needs: a planned path, a flown track, or either
DEFAULT_TOLERANCE_M = 10.0  # how far a mission's straight legs may be from the planned path (3-D)


@dataclass(frozen=True)
class ExportFormat:
    """One export format: its file name beside a run's outputs, what it needs (:data:`PLAN`,
    :data:`FLIGHT` or :data:`EITHER`; a format that takes a plan gets the plan's checked mission) and
    its writer, ``"package.module:function"`` or the function itself."""

    file_name: str
    needs: str
    writer: str | Callable


FORMATS: dict[str, ExportFormat] = {
    "qgc-plan": ExportFormat("mission.plan", PLAN, "pipeline.export.writer:qgc_plan_text"),  # QGroundControl plan file (JSON)
    "mavlink-wpl": ExportFormat("mission.waypoints", PLAN, "pipeline.export.writer:wpl_file_text"),  # QGC WPL 110 plain text
    "kml": ExportFormat("map.kml", EITHER, "pipeline.export.writer:kml_file_text"),
    "geojson": ExportFormat("map.geojson", EITHER, "pipeline.export.writer:geojson_text"),
    "tacview": ExportFormat("flight.acmi", FLIGHT, "pipeline.export.writer:acmi_file_text"),  # Tacview ACMI 2.2
}


@contextlib.contextmanager
def registered(name: str, export_format: ExportFormat) -> Iterator[ExportFormat]:
    """:data:`FORMATS` with ``name`` added while the ``with`` block runs (a test's format); a format belongs in the table for good."""
    if name in FORMATS:
        raise ValueError(f"an export format called {name!r} exists")
    FORMATS[name] = export_format
    try:
        yield export_format
    finally:
        del FORMATS[name]
