"""Check a flight log (and optionally its planned path) and write report.json and report.html.

``flightworthy check flight.csv|flight.ulg --scenario SCENARIO [--path path.json] [--from-s S] [--to-s S] --out DIR``

Prints the verdict, its grouped reasons (one line per source and kind), the diagnosis and the
report's paths. The flight is held to the corridor around the plan when the plan is known (the
log's ``lateral_cross_track_m`` / ``vertical_cross_track_m``, or ``--path``).

The CSV needs ``t_s, x_m, y_m, z_m`` (and uses ``vx_mps, vy_mps, vz_mps``, ``terrain_m`` and the
cross-track columns when present), so logs from another simulator can be checked too; a PX4 ULog
is judged on its airborne part (:mod:`pipeline.flyability.log_part`; ``--from-s``/``--to-s`` name
another part), which ``check`` prints and the report records (``judged_part``). How the flight
ended (:func:`how_it_ended`) comes from ``--termination``, else from the tracking summary named by
``--tracking`` or lying beside the log when it is provably of this log (the same run id and row
count, :mod:`pipeline.flyability.termination`), else from the judged samples alone: the last one
within the goal radius the flight recorded (or the scenario's rule) is ``goal_reached``, otherwise
``goal_not_reached``; the same with and without ``--path``.
Exit codes: 0 FLYABLE, 1 NOT_FLYABLE, 2 a malformed input or an output that cannot be written
(report.html and report.json are one set: both appear, or neither replaces its earlier copy).
"""

from __future__ import annotations

import argparse
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.cli.args import output_dir, writes_one_set
from pipeline.config.bounds import MAX_GROUND_SPEED_MPS, MAX_LOG_SPAN_S
from pipeline.errors import ConfigError

if TYPE_CHECKING:  # the scenario's type only: this module imports scenarios when it runs
    from pipeline.config.scenario import Scenario


def _termination(text: str) -> str:
    """An argparse type: a flight's termination (aircraft.types.Termination) or ``goal_not_reached``."""
    from pipeline.flyability.termination import GOAL_NOT_REACHED, TERMINATIONS

    known = (*TERMINATIONS, GOAL_NOT_REACHED)
    if text not in known:
        raise argparse.ArgumentTypeError(f"expected one of {', '.join(known)}, got {text!r}")
    return text


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("flight_csv", metavar="FLIGHT_LOG", type=Path,
                        help="flight log: CSV with a header row, or a PX4 ULog (.ulg: global, local or GPS positions)")
    parser.add_argument("--scenario", required=True, help="scenario file or built-in name the flight belongs to")
    parser.add_argument("--path", type=Path, default=None, help="path.json of the planned path (checked too)")
    parser.add_argument("--out", metavar="DIR", required=True, type=output_dir, help="output folder (created if missing)")
    parser.add_argument("--min-duration-s", type=float, default=1.0,
                        help="shorter violations are transient exceedances, not sustained violations (default 1 s)")
    parser.add_argument("--tolerance", type=float, default=None,
                        help="fraction a flown sample may exceed a curvature/climb/descent limit by (default 0.02)")
    parser.add_argument("--speed-mps", type=float, default=None,
                        help="speed the planned path is timed at (default: the airframe's cruise speed)")
    parser.add_argument("--tracking", type=Path, default=None, metavar="TRACKING_JSON",
                        help="the flight's tracking summary (default: tracking.json beside the log, if it is of this log)")
    parser.add_argument("--termination", default=None, type=_termination,
                        help="how the flight ended, e.g. goal_reached (default: the tracking summary, else the log's last sample)")
    parser.add_argument("--from-s", type=float, default=None, metavar="S",
                        help="judge the log from this time on (s; a ULog's from its start; default: a ULog's airborne part)")
    parser.add_argument("--to-s", type=float, default=None, metavar="S",
                        help="judge the log up to this time (s; default: a ULog's airborne part, a CSV's end)")
    parser.add_argument("--no-figures", action="store_true", help="write the report without figures (faster)")


@writes_one_set
def run(args: argparse.Namespace) -> int:
    from pipeline.config.scenario import load_scenario
    from pipeline.flyability.checker import FLOWN_TOLERANCE
    from pipeline.flyability.limits import judging_limits
    from pipeline.flyability.log_part import read_log_part
    from pipeline.flyability.report import (
        cruise_speed_mps,
        exit_code,
        map_warnings,
        planned_from,
        planner_summary,
    )
    from pipeline.flyability.trajectory import check_terrain_column
    from pipeline.planning import read_path_json
    from pipeline.reporting import CheckRequest, make_check_report, mean_wind_mps, refinement_record

    tolerance = FLOWN_TOLERANCE if args.tolerance is None else args.tolerance
    if not (0 <= args.min_duration_s <= MAX_LOG_SPAN_S and 0 <= tolerance <= 10.0
            and (args.speed_mps is None or 0 < args.speed_mps <= MAX_GROUND_SPEED_MPS)):
        raise ConfigError(f"--min-duration-s must be in [0, {MAX_LOG_SPAN_S:g}] s, --tolerance in [0, 10] "
                          f"and --speed-mps in (0, {MAX_GROUND_SPEED_MPS:g}] m/s")
    scenario = load_scenario(args.scenario)
    # a .ulg in the scenario's frame; the judged part: a ULog's airborne part, or --from-s/--to-s
    flown, part = read_log_part(args.flight_csv, getattr(scenario.terrain, "geo", None), from_s=args.from_s, to_s=args.to_s)
    check_terrain_column(flown, scenario.terrain, file=str(args.flight_csv))  # a log of another map
    limits = judging_limits(scenario)
    speed_mps = args.speed_mps if args.speed_mps is not None else cruise_speed_mps(scenario)
    ended = how_it_ended(args, flown, part, scenario, speed_mps)
    for note in ended.notes:
        print(f"note: {note}")
    termination, tracking = ended.termination, ended.tracking
    wind_mps = mean_wind_mps(scenario, tracking)  # the flight's wind (its tracking summary's), else the scenario's
    planned, planned_calm, planner, refinement = None, None, None, None
    if args.path is not None:
        plan = read_path_json(args.path)
        from pipeline.flying import check_path_belongs

        check_path_belongs(plan, scenario, str(args.path))
        planned = planned_from(plan, speed_mps, wind_mps)
        planned_calm = planned_from(plan, speed_mps) if wind_mps is not None else None
        planner = planner_summary(plan)
        refinement = refinement_record(plan, scenario, speed_mps, wind_mps)
    made = make_check_report(CheckRequest(
        terrain=scenario.terrain, limits=limits, planned=planned, flown=flown, scenario=scenario,
        termination=termination, tracking=tracking, seed=(planner or {}).get("seed"), planner=planner,
        speed_mps=speed_mps, min_duration_s=args.min_duration_s, flown_tolerance=tolerance, figures=not args.no_figures,
        wind_mps=wind_mps, planned_calm=planned_calm,
        extra={"judged_part": part.to_dict(), "termination_source": ended.source,
               **({"refinement": refinement} if refinement is not None else {})},
    ))
    paths = made.write(args.out)
    print(f"{made.verdict.verdict}: {scenario.name}")
    print(f"  {part.text()}")
    print(f"  how the flight ended: {termination} ({ended.source})")
    for reason in made.verdict.reasons:
        print(f"  - {reason}")
    if made.verdict.diagnosis:
        print(f"  diagnosis: {made.verdict.diagnosis}")
    for kind, why in _skipped_corridor(made.flown, limits):
        print(f"  {kind} not checked: {why}")
    for text in map_warnings(made.report):
        print(f"  warning: {text}")
    print(paths["json"])
    print(paths["html"])
    return exit_code(made.report)


def _skipped_corridor(flown_check, limits) -> list[tuple[str, str]]:
    """The kinds the flown check skipped, when they would have been judged (a finite limit)."""
    from pipeline.flyability.kinds import kind as kind_of

    if flown_check is None:
        return []
    return [(name, why) for name, why in flown_check.skipped if math.isfinite(kind_of(name).limit_of(limits))]


@dataclass(frozen=True)
class Ending:
    """How the checked flight ended, where that came from, the tracking summary used (None: the log
    alone) and notes for the console (a side file not used, a log cut short)."""

    termination: str
    source: str
    tracking: dict | None
    notes: tuple[str, ...] = ()


def how_it_ended(args: argparse.Namespace, flown, part, scenario: Scenario, speed_mps: float) -> Ending:
    """The termination of the checked flight (docs/flyability.md, "How the flight ended"):
    ``--termination``, else the tracking summary named by ``--tracking`` or lying beside the log and
    provably of this log (the same run id and row count), else inferred from the log's last sample
    with the goal radius the flight recorded (its summary, its log's first line), or the scenario's
    rule for a log that recorded none. Never from a summary of another run, nor from the whole flight's
    summary when ``part`` (:class:`pipeline.flyability.log_part.JudgedPart`) is a part of the log."""
    from pipeline.flyability.termination import (
        goal_radius_m,
        infer_termination,
        read_log_record,
        recorded_radius_m,
        run_id,
        termination_of,
        tracking_mismatch,
    )
    from pipeline.inputs import read_json_file

    rows, flown_id = len(flown), run_id(flown.t_s, flown.position_m)
    record = read_log_record(args.flight_csv) if args.flight_csv.suffix.lower() != ".ulg" else None
    notes = []
    whole = part.samples == part.of
    if record is not None and whole and (record.rows, record.run_id) != (rows, flown_id):
        notes.append(f"the log holds {rows} rows (run {flown_id}); its first line announces {record.rows} rows of run "
                     f"{record.run_id}: it was cut short or edited, and is judged as it is")
    tracking, tracking_file = None, None
    if not whole:  # a part of the log is judged: the whole flight's summary does not say how the part ended
        named = args.tracking or (args.flight_csv.parent / "tracking.json" if os.path.lexists(args.flight_csv.parent / "tracking.json") else None)
        if named is not None:
            notes.append(f"{named} not used: it sums up the whole flight, and a part of the log is judged")
    elif args.tracking is not None:
        tracking_file = str(args.tracking)
        tracking = read_json_file(args.tracking, what="a tracking summary (tracking.json)")
        if not isinstance(tracking, dict):
            raise ConfigError("expected a JSON object (the tracking summary `flightworthy fly` writes)", file=tracking_file)
        mismatch = tracking_mismatch(tracking, flown_id, rows)
        if mismatch is not None and "run_id" in tracking:
            raise ConfigError(f"not the summary of this log: {mismatch}", file=tracking_file, key="run_id")
        if mismatch is not None:
            notes.append(f"{tracking_file}: {mismatch}; used because it was named")
    else:
        sidecar = args.flight_csv.parent / "tracking.json"
        if os.path.lexists(sidecar):
            try:
                candidate = read_json_file(sidecar, what="a tracking summary (tracking.json)")
                why = tracking_mismatch(candidate, flown_id, rows) if isinstance(candidate, dict) else "it is not a JSON object"
            except ConfigError as error:
                candidate, why = None, error.problems[0].split(": ", 1)[-1]
            if why is None:
                tracking, tracking_file = candidate, str(sidecar)
            else:
                notes.append(f"{sidecar} not used: {why}")
    if args.termination is not None:
        return Ending(args.termination, "--termination", tracking, tuple(notes))
    if tracking is not None:
        return Ending(termination_of(tracking, tracking_file), f"{tracking_file}, the summary of run {flown_id}", tracking, tuple(notes))
    radius_m = recorded_radius_m(None, record)
    radius_source = "recorded in the log's first line"
    if radius_m is None:
        straight_m = math.dist(scenario.start_m, scenario.goal_m)
        radius_m = goal_radius_m(scenario, cruise_speed_mps=speed_mps, length_m=straight_m)
        radius_source = ("the scenario's [flight] goal_radius_m" if scenario.flight.goal_radius_m > 0
                         else f"the automatic rule for the straight start-to-goal distance, {straight_m:.0f} m")
    termination, distance_m = infer_termination(flown.position_m[-1], scenario.goal_m, radius_m)
    source = f"inferred from the log: its last sample is {distance_m:.1f} m from the goal, goal radius {radius_m:.1f} m ({radius_source})"
    return Ending(termination, source, None, tuple(notes))
