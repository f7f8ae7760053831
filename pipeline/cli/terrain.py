"""Draw a scenario's terrain (hillshaded top view and 3-D surface) with start and goal: DIR/terrain.png."""

from __future__ import annotations

import argparse

from pipeline.cli.args import output_dir


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario file or built-in name (see `flightworthy scenarios`)")
    parser.add_argument("--out", metavar="DIR", required=True, type=output_dir, help="output folder (created if missing)")


def run(args: argparse.Namespace) -> int:
    from pipeline.config.scenario import load_scenario

    scenario = load_scenario(args.scenario)  # validate before the (slower) plotting import
    from pipeline.plots.terrain import write_terrain_png

    title = f"{scenario.name}: {scenario.description}" if scenario.description else scenario.name
    path = write_terrain_png(
        args.out / "terrain.png", scenario.terrain, start_m=scenario.start_m, goal_m=scenario.goal_m,
        ceiling_m=scenario.ceiling_m, title=title,
    )
    print(path)
    return 0
