"""The ``flightworthy`` command line: one sub-command per module of :mod:`pipeline.cli`.

Each command module has a docstring (its first line is the help text), ``add_arguments(parser)``
and ``run(args) -> int``. Modules are imported only when their command runs, so ``--help`` and
light commands start fast. Exit codes are :mod:`pipeline.errors`'s. A configuration error prints
one line per problem; a planner that found no path (:class:`pipeline.errors.NoPathFound`) one line
and exit 3 (a job ERROR); any other exception prints one line and exits with the internal-error code
(4); ``--debug`` (anywhere on the command line) adds the traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback

from pipeline import interrupt
from pipeline.cli.args import CommandParser
from pipeline.cli.console import guarded_console
from pipeline.errors import EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_JOB_ERROR, EXIT_USAGE, ConfigError, NoPathFound
from planners.names import planner_list

# name -> (module, help). Help lives here so that --help imports nothing heavy.
COMMANDS: dict[str, tuple[str, str]] = {
    "scenarios": ("pipeline.cli.scenarios", "list the built-in scenarios"),
    "terrain": ("pipeline.cli.terrain", "draw a scenario's terrain with start and goal"),
    "plan": ("pipeline.cli.plan", f"plan a path with {planner_list()}: path.json and path.png"),
    "fly": ("pipeline.cli.fly", "fly a path in JSBSim with the NMPC or L1: flight.csv, tracking.json, flight.png"),
    "check": ("pipeline.cli.check", "check a flight log (and its planned path) against the limits; write the flyability report"),
    "export": ("pipeline.cli.export", "export a path or a flight: QGroundControl .plan, QGC WPL, KML, GeoJSON, Tacview ACMI"),
    "envelope": ("pipeline.cli.envelope", "measure an airframe's envelope from JSBSim trims (envelope.json, envelope.png)"),
    "batch": ("pipeline.cli.batch", "plan and fly many scenarios; flyability reports per job and scenario"),
    "reproduce": ("pipeline.cli.reproduce", "reproduce the IPSO paper's experiment: 60 runs per algorithm, tables, statistics, plots; ablation; init study"),
}

DEBUG_FLAG = "--debug"


def _version() -> str:
    from importlib import metadata  # only for --version: it reads every installed package's metadata

    try:
        return metadata.version("flightworthy")
    except metadata.PackageNotFoundError:
        return "unknown"


class _VersionAction(argparse.Action):
    """``--version``, looked up only when asked (argparse's own action needs the string up front)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"flightworthy {_version()}")  # on stdout, as argparse's own version action
        parser.exit()


_Parser = CommandParser  # usage errors: short, with a did-you-mean (pipeline/cli/args.py)


def build_parser(selected: str | None = None) -> argparse.ArgumentParser:
    """The full parser; only ``selected``'s module is imported to add its arguments."""
    parser = _Parser(prog="flightworthy", description="Plan a UAV path, fly it in JSBSim, and check whether it is flyable.")
    parser.add_argument("--version", action=_VersionAction, help="show the version and exit")
    parser.add_argument(DEBUG_FLAG, action="store_true", help="show the traceback of an internal error (accepted anywhere)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (module_name, help_text) in COMMANDS.items():
        command_parser = sub.add_parser(name, help=help_text, description=help_text)
        if name == selected:
            importlib.import_module(module_name).add_arguments(command_parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = DEBUG_FLAG in argv
    argv = [a for a in argv if a != DEBUG_FLAG]
    with guarded_console():  # a closed stdout (`| head -1`) never decides whether files are written
        return _run(argv, debug)


def _run(argv: list[str], debug: bool) -> int:
    with interrupt.handling():  # Ctrl-C always stops, also when a library swallowed it (pipeline/interrupt.py)
        return _command(argv, debug)


def _command(argv: list[str], debug: bool) -> int:
    selected = next((a for a in argv if a in COMMANDS), None)
    prog = f"flightworthy {selected}" if selected else "flightworthy"
    try:
        parser = build_parser(selected)
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return EXIT_USAGE
        module = importlib.import_module(COMMANDS[args.command][0])
        return int(module.run(args))
    except ConfigError as error:
        for line in error.problems:
            print(f"{prog}: error: {line}", file=sys.stderr)
        return EXIT_USAGE
    except NoPathFound as error:  # the planner's answer, not a crash: the job's ERROR, nothing flown
        print(f"{prog}: {error}", file=sys.stderr)
        return EXIT_JOB_ERROR
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as error:  # noqa: BLE001 (the one place that turns any failure into a line and a code)
        if interrupt.requested():  # the interrupt, surfacing inside a library as another exception
            print(f"{prog}: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        if debug:
            traceback.print_exc(file=sys.stderr)
        print(f"{prog}: internal error: {_one_line(error)}"
              + ("" if debug else f" (run with {DEBUG_FLAG} for the traceback)"), file=sys.stderr)
        return EXIT_INTERNAL


def _one_line(error: BaseException) -> str:
    """An exception as one line: resource errors say which file or limit, others their type and text."""
    if isinstance(error, MemoryError):
        return "out of memory (the input asks for more than this machine has)"
    if isinstance(error, OSError) and error.filename:
        return f"{error.filename}: {error.strerror or error}"
    text = " ".join(str(error).split())
    return f"{type(error).__name__}: {text}" if text else type(error).__name__


if __name__ == "__main__":
    sys.exit(main())
