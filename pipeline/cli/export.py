"""Export a planned path or a flown track for an autopilot or a viewer.

``flightworthy export path.json|flight.csv --scenario S --format qgc-plan|mavlink-wpl|kml|geojson|tacview --out FILE``

A mission (``qgc-plan``, ``mavlink-wpl``) gets waypoints whose straight legs stay within
``--tolerance-m`` of the plan, and is itself checked: fly-by turns at the airframe's minimum turn
radius against the terrain and the limits (docs/geo.md). ``--path`` adds the plan to a flight's
KML/GeoJSON. :func:`add_export_option` and :func:`write_exports` give ``plan``, ``fly`` and
``batch`` their ``--export FORMAT`` (repeatable). Exit codes: 0 written (and the mission keeps the
limits), 1 the exported mission breaks a limit (the file is still written), 2 a bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.cli.args import output_file
from pipeline.config.bounds import MAX_EXPORT_TOLERANCE_M, MIN_EXPORT_TOLERANCE_M
from pipeline.errors import ConfigError
from pipeline.export.formats import DEFAULT_TOLERANCE_M, FORMATS

if TYPE_CHECKING:  # the scenario's type only: this module imports scenarios when it runs
    from pipeline.config.scenario import Scenario

FORMAT_NAMES = tuple(FORMATS)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", metavar="PATH_OR_FLIGHT", type=Path,
                        help="path.json (from plan) or flight.csv (from fly)")
    parser.add_argument("--scenario", required=True, help="scenario file or built-in name the path belongs to")
    parser.add_argument("--format", required=True, choices=FORMAT_NAMES, help="output format")
    parser.add_argument("--out", metavar="FILE", required=True, type=output_file, help="file to write")
    parser.add_argument("--path", type=Path, default=None, help="with a flight.csv: its path.json (the plan on the map)")
    parser.add_argument("--map-png", type=output_file, default=None, metavar="PNG",
                        help="with --format kml: draw the written KML, read back, over the terrain")
    _add_mission_options(parser)


def _add_mission_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--tolerance-m", type=float, default=DEFAULT_TOLERANCE_M,
                        help=f"how far the mission's straight legs may be from the plan (default {DEFAULT_TOLERANCE_M:g} m)")
    parser.add_argument("--rtl", action="store_true", help="end the mission with return-to-launch")


def add_export_option(parser: argparse.ArgumentParser) -> None:
    """``--export FORMAT`` (repeatable) and the mission options, for plan, fly and batch."""
    parser.add_argument("--export", action="append", default=[], choices=FORMAT_NAMES, metavar="FORMAT",
                        help=f"also export: {' | '.join(FORMAT_NAMES)} (repeatable; docs/geo.md)")
    _add_mission_options(parser)


def check_export_args(args, *, have_plan: bool, have_flight: bool) -> None:
    """ConfigError before any work: a format without its input, a bad tolerance."""
    from pipeline.export.writer import check_formats

    if not MIN_EXPORT_TOLERANCE_M <= args.tolerance_m <= MAX_EXPORT_TOLERANCE_M:  # NaN and infinities too
        raise ConfigError(f"--tolerance-m: expected {MIN_EXPORT_TOLERANCE_M:g} to {MAX_EXPORT_TOLERANCE_M:g} m "
                          f"(how far the mission's legs may be from the plan), got {args.tolerance_m:g}", key="tolerance_m")
    check_formats(args.export if hasattr(args, "export") else [args.format], have_plan=have_plan, have_flight=have_flight)


def write_exports(directory: Path, formats, *, scenario: Scenario, planned_m=None, track=None, tolerance_m: float = DEFAULT_TOLERANCE_M,
                  rtl: bool = False) -> bool:
    """Each format beside a run's outputs (``pipeline.export.formats.FORMATS`` names the files); prints
    each file, then the notes and the mission check once; True when the mission keeps the limits."""
    from pipeline.export.writer import export, plan_mission

    mission = plan_mission(scenario, planned_m, tolerance_m) if planned_m is not None else None
    notes: dict[str, None] = {}
    for fmt in dict.fromkeys(formats):
        result = export(fmt, Path(directory) / FORMATS[fmt].file_name, scenario=scenario, planned_m=planned_m, track=track,
                        tolerance_m=tolerance_m, rtl=rtl, mission=mission)
        print(result.path)
        notes.update(dict.fromkeys(result.notes))
    for note in notes:
        print(f"  {note}")
    return mission is None or mission.ok


def run(args: argparse.Namespace) -> int:
    from pipeline.cli.args import say_terrain_notes
    from pipeline.config.scenario import load_scenario
    from pipeline.export.writer import export, read_track
    from pipeline.flyability.trajectory import check_terrain_column, read_flight_csv
    from pipeline.flying import check_path_belongs
    from pipeline.planning import read_path_json

    is_plan = args.source.suffix.lower() == ".json"
    path_json = args.source if is_plan else args.path
    check_export_args(args, have_plan=path_json is not None, have_flight=not is_plan)
    if args.map_png is not None and args.format != "kml":
        raise ConfigError("--map-png needs --format kml", key="map_png")
    scenario = load_scenario(args.scenario)
    say_terrain_notes(scenario)
    planned = None
    if path_json is not None:
        read = read_path_json(path_json)
        check_path_belongs(read, scenario, str(path_json))  # a mission for another map is refused, as in fly and check
        planned = read.samples_m
    track = None
    if not is_plan:
        flown = read_flight_csv(args.source)
        check_terrain_column(flown, scenario.terrain, file=str(args.source))  # flown over this scenario's terrain
        track = read_track(args.source, flown)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    result = export(args.format, args.out, scenario=scenario, planned_m=planned, track=track,
                    tolerance_m=args.tolerance_m, rtl=args.rtl)
    print(result.path)
    for note in result.notes:
        print(f"  {note}")
    if args.map_png is not None:
        from pipeline.export.writer import frame_of
        from pipeline.plots.geo_map import write_kml_map_png

        print(write_kml_map_png(args.map_png, scenario.terrain, frame_of(scenario)[0], result.path,
                                title=f"{scenario.name}: {args.out.name} read back over the terrain"))
    return 0 if result.mission is None or result.mission.ok else 1
