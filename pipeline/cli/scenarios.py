"""List the built-in scenarios: name, terrain kind, map size and description."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = "Use a name with any command that takes a SCENARIO, e.g. `flightworthy terrain paper --out out/`."


def map_size_text(size_m) -> str:
    """``100 x 100 m`` or, from 10 km up, ``15.9 x 15.9 km``."""
    sx, sy = size_m
    if max(sx, sy) >= 10_000:
        return f"{sx / 1000:.1f} x {sy / 1000:.1f} km"
    return f"{sx:g} x {sy:g} m"


def run(args: argparse.Namespace) -> int:
    from pipeline.config.scenario import builtin_names, load_scenario

    rows = []
    for name in builtin_names():
        scenario = load_scenario(name)
        config = scenario.terrain_config
        rows.append((name, config.kind, map_size_text(config.size_m), scenario.description))
    header = ("name", "terrain", "map size", "description")
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(3)]
    for row in (header, *rows):
        print("  ".join(cell.ljust(width) for cell, width in zip(row[:3], widths)) + "  " + row[3])
    return 0
