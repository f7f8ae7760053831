"""Plan and fly many scenarios: flyability reports per job and per scenario, resumable.

``flightworthy batch [BATCH.toml | SCENARIO... | DIR] --out DIR``; with no argument it runs the
built-in suite (``pipeline/config/suites/default.toml``). Exit codes: 0 every job FLYABLE, 1 some
NOT_FLYABLE, 2 usage or configuration error, 3 some job ERROR, 130 interrupted.

Progress (stderr, :class:`pipeline.progress.Progress`): the jobs done, every verdict's count, the
elapsed time, an ETA and the running jobs with their phase; ``--quiet`` shows only the last line,
which counts every verdict and says what the exit code means.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from pipeline.cli.args import output_dir, overrides, say_no_compiler
from pipeline.cli.export import add_export_option, check_export_args, write_exports
from pipeline.cli.monte_carlo import add_monte_carlo_options, monte_carlo_changes
from pipeline.config.batch_file import BATCH_SPEC, BatchConfig, default_suite, is_batch_file, load_batch, load_suite, scenario_batch
from pipeline.config.bounds import MAX_WORKERS
from pipeline.errors import ConfigError
from pipeline.executors import EXECUTOR_KINDS, check_dask_address, default_workers
from pipeline.registry import REFINEMENTS
from planners.names import planner_list


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("inputs", nargs="*", metavar="BATCH.toml | SCENARIO... | DIR",
                        help="a batch file, scenario files or built-in names, or a folder of scenario files; none = the built-in suite")
    parser.add_argument("--suite", default=None, metavar="NAME",
                        help="a built-in suite instead of inputs: default (the one run without inputs) or hard (docs/batch.md)")
    parser.add_argument("--out", metavar="DIR", required=True, type=output_dir, help="output folder (created if missing)")
    parser.add_argument("--executor", choices=EXECUTOR_KINDS, default="process", help="where jobs run (default: process)")
    parser.add_argument("--workers", type=int, default=None, help="parallel workers (default: the number of cores)")
    parser.add_argument("--dask-address", default=None, help="address of an existing Dask scheduler (with --executor dask)")
    parser.add_argument("--resume", action="store_true", help="skip jobs whose report exists with the same settings")
    parser.add_argument("--seeds", type=int, default=None, help="repetitions per combination (overrides the batch file)")
    parser.add_argument("--planners", nargs="+", default=None, metavar="PLANNER", help=f"planners to run, of {planner_list(' ', ' ')} or package.module:Name "
                        "(overrides the batch file)")
    parser.add_argument("--root-seed", type=int, default=None, help="root seed of the job seeds (overrides the batch file)")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr, only the last line (the verdict counts)")
    add_export_option(parser)
    parser.add_argument("--refine", choices=REFINEMENTS, default=None,
                        help="NLP refinement of every planned path (overrides the batch file and the scenarios' [planner] refine)")
    add_monte_carlo_options(parser, batch=True)


def config_from_inputs(inputs: list[str]) -> BatchConfig:
    """The batch named by the positional arguments (see the module docstring)."""
    if not inputs:
        return default_suite()
    # os.path's tests: a name the system refuses (too long) is no file, where Path's raised (exit 4)
    if len(inputs) == 1 and os.path.isdir(inputs[0]):
        files = sorted(str(p) for p in Path(inputs[0]).glob("*.toml"))
        if not files:
            raise ConfigError("no *.toml scenario file in this folder", file=inputs[0])
        batch_files = [f for f in files if is_batch_file(f)]
        if batch_files:
            raise ConfigError(f"the folder holds a batch file ({batch_files[0]}): pass it alone", file=inputs[0])
        return scenario_batch(files, source=inputs[0])
    if len(inputs) == 1 and inputs[0].endswith(".toml") and os.path.isfile(inputs[0]) and is_batch_file(inputs[0]):
        return load_batch(inputs[0])
    batch_files = [i for i in inputs if i.endswith(".toml") and os.path.isfile(i) and is_batch_file(i)]
    if batch_files:
        raise ConfigError("a batch file must be the only argument", file=batch_files[0])
    return scenario_batch(list(inputs))


OVERRIDES = {"seeds": "seeds", "planners": "planners", "root_seed": "root_seed", "refine": "refine"}  # option -> [batch] key


def check_overrides(args: argparse.Namespace) -> dict:
    """The batch file's keys the command line overrides, through the batch file's own bounds
    (:data:`pipeline.config.batch_file.BATCH_SPEC`); ConfigError naming the option."""
    from pipeline import registry

    problems = []
    if args.planners is not None:
        args.planners = list(dict.fromkeys(args.planners))
        problems = [f"--planners: {problem}" for name in args.planners if (problem := registry.check_name("planner", name))]
    values = {}
    for read in (lambda: overrides(args, BATCH_SPEC, OVERRIDES), lambda: monte_carlo_changes(args)):  # turbulence_seeds, min_p_flyable
        try:
            values.update(read())
        except ConfigError as error:
            problems += error.problems
    if problems:  # every option's problem at once
        raise ConfigError(problems[0], key=problems[0].split(":", 1)[0].lstrip("-"), problems=problems)
    return values


def config_of(args: argparse.Namespace, say) -> BatchConfig:
    """The batch of ``--suite`` or of the positional inputs (not both); a suite's planner whose extra is
    missing is left out, and ``say`` tells so."""
    if args.suite is None:
        return config_from_inputs(args.inputs)
    if args.inputs:
        raise ConfigError("--suite runs a built-in suite: give it without batch files or scenarios", key="suite")
    config, missing = load_suite(args.suite)
    for planner in missing:
        say(f"suite {args.suite!r}: planner {planner!r} left out (pip install 'flightworthy[{planner}]' adds it)")
    return config


def run(args: argparse.Namespace) -> int:
    from pipeline.batch.lock import batch_lock

    workers = default_workers() if args.workers is None else args.workers
    if not 1 <= workers <= MAX_WORKERS:
        raise ConfigError(f"--workers: expected 1 to {MAX_WORKERS}, got {workers}", key="workers")
    if args.dask_address is not None and args.executor != "dask":
        raise ConfigError("--dask-address needs --executor dask", key="dask-address")
    if args.dask_address is not None:  # an empty one too: it ran a local cluster
        check_dask_address(args.dask_address)  # before any job: a typo stopped the batch after it started
    check_export_args(args, have_plan=True, have_flight=True)
    changes = check_overrides(args)  # the options' own errors first, naming the option, not the batch file
    say = (lambda text: None) if args.quiet else (lambda text: print(f"flightworthy batch: {text}", file=sys.stderr))
    with batch_lock(args.out, on_note=say):  # one batch per folder: a second one is refused here, naming the holder
        return _run_batch(args, workers, changes, say)


def _run_batch(args: argparse.Namespace, workers: int, changes: dict, say) -> int:
    from pipeline.batch.jobs import expand_jobs
    from pipeline.batch.runner import run_batch

    config = config_of(args, say).replace(**changes)
    jobs = expand_jobs(config, notify=say)  # validates the batch and every scenario before any job starts
    parallel = 1 if args.executor == "serial" else workers
    say(f"{len(jobs)} jobs from {config.source} on {args.executor} x{parallel} -> {args.out}")
    if not args.quiet:
        say_no_compiler(*{job.controller for job in jobs})
    progress = None if args.quiet else make_progress(len(jobs), workers=parallel)
    handler = _NoteHandler(progress)
    logging.getLogger("pipeline").addHandler(handler)  # the batch's own warnings: one line each, no traceback
    try:
        result = run_batch(jobs, args.out, executor=args.executor, workers=workers, dask_address=args.dask_address,
                           resume=args.resume, progress=progress)
    finally:
        logging.getLogger("pipeline").removeHandler(handler)
    if result.skipped:
        say(f"{result.skipped} jobs were already complete (--resume)")
    if args.export:
        export_jobs(jobs, Path(args.out), args)
    say(f"summary in {Path(args.out) / 'index.html'}")
    print(f"flightworthy batch: {final_line(result)}", file=sys.stderr)
    return result.exit_code


class _NoteHandler(logging.Handler):
    """Warnings of the batch process (e.g. a scenario report that cannot be written) as one line on
    the progress display, never a traceback; the jobs' own records go to their job.log."""

    def __init__(self, progress) -> None:
        super().__init__(level=logging.WARNING)
        self.progress = progress

    def emit(self, record: logging.LogRecord) -> None:
        first = record.getMessage().splitlines()[0] if record.getMessage() else record.levelname
        reason = f": {record.exc_info[1]}" if record.exc_info and record.exc_info[1] is not None else ""
        text = f"{record.levelname.lower()}: {first}{reason}"
        if self.progress is not None:
            self.progress.note(text)
        else:
            print(f"flightworthy batch: {text}", file=sys.stderr)


def make_progress(total: int, *, workers: int, stream=None, tty: bool | None = None, clock=None):
    """The batch's progress display: every verdict counted, ETA over ``workers``."""
    from pipeline.flyability.verdict import VERDICTS
    from pipeline.progress import Progress

    extra = {} if clock is None else {"clock": clock}
    return Progress(total, categories=VERDICTS, workers=workers, stream=stream, tty=tty, **extra)


def export_jobs(jobs, out: Path, args: argparse.Namespace) -> None:
    """``--export``: every finished job's plan and flight in each format, beside its outputs."""
    from pipeline.batch.job import has_rows, shown_flight_dir
    from pipeline.batch.jobs import job_scenario
    from pipeline.config.scenario import load_scenario
    from pipeline.export.writer import read_track
    from pipeline.planning import read_path_json

    scenarios = {}
    for job in jobs:
        directory = out / job.rel_dir
        if not (directory / "path.json").is_file():
            continue  # a job that failed before planning has nothing to export
        if job.scenario_ref not in scenarios:
            scenarios[job.scenario_ref] = load_scenario(job.scenario_ref)
        flight = shown_flight_dir(directory) / "flight.csv"  # a plan flown N times: its worst flight
        flew = flight.is_file() and has_rows(flight)  # a flight that never started has no track
        formats = [f for f in args.export if f != "tacview" or flew]
        write_exports(directory, formats, scenario=job_scenario(scenarios[job.scenario_ref], job),
                      planned_m=read_path_json(directory / "path.json").samples_m,
                      track=read_track(flight) if flew else None, tolerance_m=args.tolerance_m, rtl=args.rtl)


def final_line(result) -> str:
    """Every verdict's count and what the exit code means, e.g. ``24 of 24 jobs: 8 FLYABLE, 16
    NOT_FLYABLE, 0 ERROR; exit 1 (some verdict NOT_FLYABLE)``, and how often a worker died."""
    from pipeline.errors import EXIT_MEANINGS
    from pipeline.flyability.verdict import VERDICTS

    counts = ", ".join(f"{sum(s.verdict == v for s in result.summaries)} {v}" for v in VERDICTS)
    code = result.exit_code
    deaths = getattr(result, "worker_deaths", 0)
    died = f"; a worker process died {deaths} time{'s' if deaths > 1 else ''} (its jobs were run again)" if deaths else ""
    return f"{len(result.summaries)} of {result.total} jobs: {counts}{died}; exit {code} ({EXIT_MEANINGS[code]})"
