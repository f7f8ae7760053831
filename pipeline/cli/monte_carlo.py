"""``--monte-carlo N`` and ``--min-p-flyable P`` of ``fly`` and ``batch``: a plan flown N times in turbulence.

The options set the ``[batch]`` keys ``turbulence_seeds`` and ``min_p_flyable`` and are read
through the same fields (:func:`pipeline.config.batch_file.monte_carlo_options`: one bounds table,
a bad value is exit 2 naming the option). ``fly --monte-carlo N`` with N > 1 plans once, flies the
plan with the N turbulence seeds of :func:`pipeline.seeds.turbulence_seeds` and always checks
(P(FLYABLE) is what the N flights are for): ``OUT/flights/seed-<k>/`` per flight and the plan's
``report.json``, ``report.html`` (:mod:`pipeline.batch.monte_carlo`); the exit code is the plan's
verdict's (docs/batch.md, "Flyability as a probability").
"""

from __future__ import annotations

import argparse
import sys

from pipeline.config.batch_file import MonteCarlo, monte_carlo_of, monte_carlo_options
from pipeline.config.bounds import MAX_TURBULENCE_SEEDS
from pipeline.errors import ConfigError


def add_monte_carlo_options(parser: argparse.ArgumentParser, *, batch: bool) -> None:
    where = "each job's plan" if batch else "the plan"
    parser.add_argument("--monte-carlo", type=int, default=None, metavar="N",
                        help=f"fly {where} N times with independent turbulence seeds (1 to {MAX_TURBULENCE_SEEDS}; "
                        + ("overrides the batch file's turbulence_seeds)" if batch else "default 1); N > 1 reports P(FLYABLE)"))
    parser.add_argument("--min-p-flyable", type=float, default=None, metavar="P",
                        help="with N > 1: FLYABLE when at least this share of the flights is, in (0, 1] (default 1: every flight"
                        + ("; overrides the batch file's min_p_flyable)" if batch else ")"))


def monte_carlo_changes(args: argparse.Namespace) -> dict:
    """The ``[batch]`` keys the options set (``{}`` when neither is given); ConfigError naming a bad one."""
    return monte_carlo_options(args.monte_carlo, args.min_p_flyable)


def fly_monte_carlo_of(args: argparse.Namespace) -> MonteCarlo | None:
    """``fly``'s Monte Carlo flights, or None for one flight; checked before any work."""
    values = monte_carlo_changes(args)
    monte_carlo = monte_carlo_of(values.get("turbulence_seeds", 1), values.get("min_p_flyable", 1.0))
    if monte_carlo is None and "min_p_flyable" in values:
        raise ConfigError("--min-p-flyable judges N > 1 flights of the plan: give --monte-carlo N too (one flight is "
                          "FLYABLE or not)", key="min-p-flyable")
    if monte_carlo is not None and args.export:
        raise ConfigError("--export writes one flight: with --monte-carlo N > 1 export a flight of its own with "
                          "`fly --path OUT/path.json --seed <its turbulence seed> --export ...`", key="export")
    return monte_carlo


def fly_monte_carlo(args: argparse.Namespace, scenario, planned, samples, monte_carlo: MonteCarlo) -> int:
    """``fly --monte-carlo N``: the plan (``planned``, its ``samples``) flown N times into ``args.out``; the exit code."""
    from pipeline.batch.monte_carlo import fly_plan
    from pipeline.flyability.report import exit_code
    from pipeline.flying import fly_scenario, write_flight_outputs
    from pipeline.io import write_report_files
    from pipeline.reporting import flight_request, verdict_lines
    from pipeline.seeds import turbulence_seeds

    count = monte_carlo.flights
    turbulence = args.turbulence or scenario.wind.turbulence
    if args.plant != "jsbsim" or turbulence == "none":  # the seeds move JSBSim's turbulence and nothing else
        why = f"the {args.plant} plant has no turbulence" if args.plant != "jsbsim" else "there is no turbulence"
        print(f"note: {why}: the {count} flights are one flight {count} times", file=sys.stderr)

    def fly_one(index: int, seed: int, folder):
        flight = fly_scenario(scenario, samples, aircraft=args.aircraft, controller=args.controller, wind=args.wind,
                              turbulence=args.turbulence, seed=seed, plant=args.plant,
                              path_source=str(args.path) if args.path is not None else None,
                              on_compile=lambda compiling: compiling and print(f"fly: {compiling} ...", file=sys.stderr))
        write_flight_outputs(folder, flight, plot=False)
        t = flight.tracking
        print(f"flight {index + 1}/{count} (turbulence seed {seed}): {t['termination']} after {t['duration_s']:.1f} s; "
              f"cross-track RMS {t['cross_track_rms_m']:.2f} m, max {t['cross_track_max_m']:.2f} m")
        return flight_request(scenario, planned, flight, figures=False)

    made = fly_plan(args.out, turbulence_seeds(args.seed, count), fly_one, min_p_flyable=monte_carlo.min_p_flyable,
                    plan_seed=args.seed)
    write_report_files(args.out, made.report, made.html)
    print("\n".join(verdict_lines(made.report)))
    print(args.out / "report.html")
    return exit_code(made.report)
