"""Fly a planned path in JSBSim (or the point-mass model) with the NMPC or L1: DIR/flight.csv, tracking.json, flight.png."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pipeline import registry
from pipeline.cli.args import check_names, output_dir, parse_wind, say_no_compiler, say_terrain_notes, seed, writes_one_set
from pipeline.cli.export import add_export_option, check_export_args, write_exports
from pipeline.cli.monte_carlo import add_monte_carlo_options, fly_monte_carlo, fly_monte_carlo_of
from planners.names import planner_list


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario file or built-in name (see `flightworthy scenarios`)")
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--path", type=Path, metavar="PATH_JSON", help="fly this path.json (from `flightworthy plan`)")
    source.add_argument("--planner", metavar="NAME", help=f"plan first with this planner: {planner_list(' | ', ' | ')} | package.module:Name "
                        "(default: the scenario's)")
    parser.add_argument("--refine", choices=registry.REFINEMENTS, default=None,
                        help="with --planner (or no --path): NLP refinement of the planned path (default: the scenario's "
                        "[planner] refine)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the planner and of the turbulence (default 0)")
    parser.add_argument("--aircraft", metavar="NAME", help=f"{' | '.join(registry.airframe_names())} (default: the scenario's [aircraft])")
    parser.add_argument("--controller", metavar="NAME", help="nmpc | l1 | package.module:Name (default: the scenario's)")
    parser.add_argument("--wind", type=parse_wind, metavar="SPEED_MPS@FROM_DEG",
                        help="steady wind, e.g. 8@270 = 8 m/s from the west (default: the scenario's [wind])")
    parser.add_argument("--turbulence", choices=registry.turbulence_levels(),
                        help="turbulence level (default: the scenario's [wind] turbulence)")
    parser.add_argument("--plant", choices=registry.PLANTS, default="jsbsim", help="simulator (default jsbsim)")
    parser.add_argument("--out", metavar="DIR", required=True, type=output_dir, help="output folder (created if missing)")
    parser.add_argument("--report", action="store_true",
                        help="also check the plan and the flight: report.json, report.html (exit 1 if not flyable)")
    add_export_option(parser)
    add_monte_carlo_options(parser, batch=False)


@writes_one_set  # path.json, flight.csv, tracking.json, flight.png and the report: one set
def run(args: argparse.Namespace) -> int:
    from pipeline.config.scenario import load_scenario, with_aircraft
    from pipeline.flying import check_controller_rate, check_path_belongs, fly_scenario, write_flight_outputs
    from pipeline.planning import plan, read_path_json, write_path_json

    check_names(planner=args.planner, aircraft=args.aircraft, controller=args.controller)
    check_export_args(args, have_plan=True, have_flight=True)
    monte_carlo = fly_monte_carlo_of(args)  # N > 1 flights of one plan: None for one
    scenario = load_scenario(args.scenario)
    say_terrain_notes(scenario, report=args.report or monte_carlo is not None)
    if args.aircraft:  # planned, refined and judged for the airframe that flies (its limits and ceiling)
        scenario = with_aircraft(scenario, args.aircraft)
    check_controller_rate(scenario, aircraft=args.aircraft, plant=args.plant)  # before planning
    if args.path is not None and args.refine is not None:
        from pipeline.errors import ConfigError

        raise ConfigError("--refine applies when fly plans the path itself (--planner or neither); a --path is flown as written",
                          key="refine")
    if args.path is not None:
        planned = read_path_json(args.path)
        check_path_belongs(planned, scenario, str(args.path))
        samples = planned.samples_m
    else:
        planned = plan(scenario, planner=args.planner, seed=args.seed, refine=args.refine)
        write_path_json(args.out, planned)
        samples = planned.path_to_fly.samples_m
    say_no_compiler(args.controller or scenario.controller.name)
    if monte_carlo is not None:
        return fly_monte_carlo(args, scenario, planned, samples, monte_carlo)
    flight = fly_scenario(scenario, samples, aircraft=args.aircraft, controller=args.controller, wind=args.wind,
                          turbulence=args.turbulence, seed=args.seed, plant=args.plant,
                          path_source=str(args.path) if args.path is not None else None,
                          on_compile=lambda compiling: compiling and print(f"fly: {compiling} ...", file=sys.stderr))
    files = write_flight_outputs(args.out, flight, terrain=scenario.terrain)
    t = flight.tracking
    print(f"{flight.controller} on {flight.plant} ({flight.aircraft}): {t['termination']} after {t['duration_s']:.1f} s; "
          f"cross-track RMS {t['cross_track_rms_m']:.2f} m, max {t['cross_track_max_m']:.2f} m; "
          f"solve median {1e3 * t['solve_time_median_s']:.2f} ms; fallbacks {t['fallbacks']}; "
          f"{t['real_time_factor']:.0f}x real time")
    if t.get("path_samples_merged"):
        print(f"note: {t['path_samples_merged']} path samples closer than 5 cm to the previous one were flown as one")
    for file in files.values():
        print(file)
    if args.export:
        from pipeline.export.writer import track_from_columns

        t = flight.tracking
        if "jsbsim_reference_lat_deg" in t:
            grid = (f"; grid convergence {t['grid_convergence_deg']:.3f} deg, scale {t['grid_scale_factor']:.6f} at the map's centre"
                    if "grid_convergence_deg" in t else "")
            print(f"flown at lat {t['jsbsim_reference_lat_deg']:.6f}, lon {t['jsbsim_reference_lon_deg']:.6f} "
                  f"(JSBSim reference: {t['jsbsim_reference']}{grid})")
        flew = len(flight.log.columns["t_s"]) >= 2  # a flight that never started has no track
        formats = [f for f in args.export if flew or f != "tacview"]
        if len(formats) < len(args.export):
            print("note: no tacview file: the flight never started")
        write_exports(args.out, formats, scenario=scenario, planned_m=samples,
                      track=track_from_columns(flight.log.columns) if flew else None, tolerance_m=args.tolerance_m, rtl=args.rtl)
    if not args.report:  # the flight's end still decides: a strike or a time-out is not flyable
        from pipeline.flyability.verdict import GOAL_REACHED, termination_exit_code

        termination = flight.tracking["termination"]
        if termination != GOAL_REACHED:
            print(f"NOT_FLYABLE: the flight did not reach the goal (termination: {termination}); --report checks the limits too")
        return termination_exit_code(termination)
    from pipeline.flyability.report import exit_code
    from pipeline.reporting import verdict_lines, write_flight_report

    report = write_flight_report(args.out, scenario, planned, flight)
    print("\n".join(verdict_lines(report)))
    print(args.out / "report.html")
    return exit_code(report)
