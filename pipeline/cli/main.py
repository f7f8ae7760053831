"""The ``flightworthy`` command line: one sub-command per module of :mod:`pipeline.cli`.

Each command module has a docstring (its first line is the help text), ``add_arguments(parser)``
and ``run(args) -> int``. Modules are imported only when their command runs, so ``--help`` and
light commands start fast. Exit codes: 0 success, 1 a verdict of NOT_FLYABLE, 2 usage or
configuration error, 3 an ERROR job.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from importlib import metadata

from pipeline.errors import ConfigError

# name -> (module, help). Help lives here so that --help imports nothing heavy.
COMMANDS: dict[str, tuple[str, str]] = {
    "scenarios": ("pipeline.cli.scenarios", "list the built-in scenarios"),
    "terrain": ("pipeline.cli.terrain", "draw a scenario's terrain with start and goal"),
    "plan": ("pipeline.cli.plan", "plan a path with ipso, cpso, abc or afsa: path.json and path.png"),
    "fly": ("pipeline.cli.fly", "fly a path in JSBSim with the NMPC or L1: flight.csv, tracking.json, flight.png"),
    "check": ("pipeline.cli.check", "check a flight log (and its planned path) against the limits; write the flyability report"),
    "envelope": ("pipeline.cli.envelope", "measure an airframe's envelope from JSBSim trims (envelope.json, envelope.png)"),
    "batch": ("pipeline.cli.batch", "plan and fly many scenarios; flyability reports per job and scenario"),
    "reproduce": ("pipeline.cli.reproduce", "reproduce the IPSO paper's experiment: 60 runs per algorithm, tables, statistics, plots; ablation; init study"),
}

EXIT_USAGE = 2


def _version() -> str:
    try:
        return metadata.version("flightworthy")
    except metadata.PackageNotFoundError:
        return "unknown"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse exits 2 already; keep its message short
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser(selected: str | None = None) -> argparse.ArgumentParser:
    """The full parser; only ``selected``'s module is imported to add its arguments."""
    parser = _Parser(prog="flightworthy", description="Plan a UAV path, fly it in JSBSim, and check whether it is flyable.")
    parser.add_argument("--version", action="version", version=f"flightworthy {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (module_name, help_text) in COMMANDS.items():
        command_parser = sub.add_parser(name, help=help_text, description=help_text)
        if name == selected:
            importlib.import_module(module_name).add_arguments(command_parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    selected = next((a for a in argv if a in COMMANDS), None)
    parser = build_parser(selected)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    module = importlib.import_module(COMMANDS[args.command][0])
    try:
        return int(module.run(args))
    except ConfigError as error:
        print(f"flightworthy {args.command}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"flightworthy {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
