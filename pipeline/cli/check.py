"""Check a flight log (and optionally its planned path) and write report.json and report.html.

``flightworthy check flight.csv --scenario SCENARIO [--path path.json] --out DIR``

Prints the verdict, its grouped reasons (one line per source and kind), the diagnosis and the
report's paths. The flight is held to the corridor around the plan when the plan is known (the
log's ``lateral_cross_track_m`` / ``vertical_cross_track_m``, or ``--path``).

The CSV needs ``t_s, x_m, y_m, z_m`` (and uses ``vx_mps, vy_mps, vz_mps``, ``terrain_m`` and the
cross-track columns when present), so logs from another simulator can be checked too. How the
flight ended comes from ``tracking.json`` beside the CSV (written by ``flightworthy fly``), else
from ``--termination``, else from the distance of the last sample to the goal (within the
scenario's goal radius: ``goal_reached``, otherwise ``goal_not_reached``).
Exit codes: 0 FLYABLE, 1 NOT_FLYABLE, 2 a malformed input or an output that cannot be written
(report.html and report.json are one set: both appear, or neither replaces its earlier copy).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from pipeline.cli.args import output_dir, writes_one_set
from pipeline.config.bounds import MAX_GROUND_SPEED_MPS, MAX_LOG_SPAN_S
from pipeline.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("flight_csv", metavar="FLIGHT_LOG", type=Path,
                        help="flight log: CSV with a header row, or a PX4 ULog (.ulg, vehicle_global_position)")
    parser.add_argument("--scenario", required=True, help="scenario file or built-in name the flight belongs to")
    parser.add_argument("--path", type=Path, default=None, help="path.json of the planned path (checked too)")
    parser.add_argument("--out", metavar="DIR", required=True, type=output_dir, help="output folder (created if missing)")
    parser.add_argument("--min-duration-s", type=float, default=1.0,
                        help="shorter violations are transient exceedances, not sustained violations (default 1 s)")
    parser.add_argument("--tolerance", type=float, default=None,
                        help="fraction a flown sample may exceed a curvature/climb/descent limit by (default 0.02)")
    parser.add_argument("--speed-mps", type=float, default=None,
                        help="speed the planned path is timed at (default: the airframe's cruise speed)")
    parser.add_argument("--termination", default=None,
                        help="how the flight ended, e.g. goal_reached (default: tracking.json or goal distance)")
    parser.add_argument("--no-figures", action="store_true", help="write the report without figures (faster)")


@writes_one_set
def run(args: argparse.Namespace) -> int:
    from pipeline.config.scenario import load_scenario
    from pipeline.flyability.checker import FLOWN_TOLERANCE
    from pipeline.flyability.report import (
        cruise_speed_mps,
        exit_code,
        judging_limits,
        map_warnings,
        planned_from,
        planner_summary,
    )
    from pipeline.flyability.trajectory import check_terrain_column, read_flight_log
    from pipeline.planning import read_path_json
    from pipeline.reporting import make_check_report

    tolerance = FLOWN_TOLERANCE if args.tolerance is None else args.tolerance
    if not (0 <= args.min_duration_s <= MAX_LOG_SPAN_S and 0 <= tolerance <= 10.0
            and (args.speed_mps is None or 0 < args.speed_mps <= MAX_GROUND_SPEED_MPS)):
        raise ConfigError(f"--min-duration-s must be in [0, {MAX_LOG_SPAN_S:g}] s, --tolerance in [0, 10] "
                          f"and --speed-mps in (0, {MAX_GROUND_SPEED_MPS:g}] m/s")
    scenario = load_scenario(args.scenario)
    flown = read_flight_log(args.flight_csv, getattr(scenario.terrain, "geo", None))  # a .ulg: in the scenario's frame
    check_terrain_column(flown, scenario.terrain, file=str(args.flight_csv))  # a log of another map
    limits = judging_limits(scenario)
    speed_mps = args.speed_mps if args.speed_mps is not None else cruise_speed_mps(scenario)
    planned, planner = None, None
    if args.path is not None:
        plan = read_path_json(args.path)
        from pipeline.flying import check_path_belongs

        check_path_belongs(plan, scenario, str(args.path))
        planned = planned_from(plan, speed_mps)
        planner = planner_summary(plan)
    tracking = _sidecar_tracking(args.flight_csv)
    termination = args.termination or (tracking or {}).get("termination")
    if termination is None:
        termination = infer_termination(flown, scenario, planned, speed_mps)
    made = make_check_report(
        terrain=scenario.terrain, limits=limits, planned=planned, flown=flown, scenario=scenario,
        termination=termination, tracking=tracking, seed=(planner or {}).get("seed"), planner=planner,
        speed_mps=speed_mps, min_duration_s=args.min_duration_s, flown_tolerance=tolerance, figures=not args.no_figures,
    )
    paths = made.write(args.out)
    print(f"{made.verdict.verdict}: {scenario.name}")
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


def infer_termination(flown, scenario, planned, speed_mps: float) -> str:
    """``goal_reached`` if the last sample is within the goal radius, else ``goal_not_reached``.

    The radius is the scenario's ``[flight] goal_radius_m``, or automatically
    ``max(3 * cruise speed * controller period, 2 % of the path length)`` (the scenario schema).
    """
    radius = scenario.flight.goal_radius_m
    if radius <= 0:
        length = planned.length_m if planned is not None else flown.length_m
        radius = max(3.0 * speed_mps / scenario.controller.rate_hz, 0.02 * length)
    last = flown.position_m[-1]
    distance = math.dist(last, scenario.goal_m)
    return "goal_reached" if distance <= radius else "goal_not_reached"


def _sidecar_tracking(flight_csv: Path) -> dict | None:
    sidecar = flight_csv.parent / "tracking.json"
    if not sidecar.is_file():
        return None
    from pipeline.inputs import read_json_file

    data = read_json_file(sidecar, what="a tracking summary (tracking.json)")
    return data if isinstance(data, dict) else None
