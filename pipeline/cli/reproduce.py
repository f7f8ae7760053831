"""reproduce the IPSO paper's experiment (runs of IPSO, CPSO, ABC, AFSA and the reference CMA-ES; ablation; initialization study)

Writes to ``--out``: ``runs.csv``, ``table.md``, ``table.csv``, ``stats.json``, ``convergence.png``,
``boxplot.png``, ``paths.png`` (comparison, or the IPSO ablation with ``--ablation``), and
``init_study.csv`` / ``init_study.md`` with ``--init-study``. ``--init-study`` alone runs only the
study; add ``--ablation`` or ``--compare`` to run an experiment too.
"""

from __future__ import annotations

import argparse

from pipeline.cli.args import output_dir
from pipeline.config import bounds
from pipeline.progress import Progress
from planners.optimizer import MAX_EVALUATIONS

DEFAULT_ROOT_SEED = 20261213
DEFAULT_SCENARIO = "paper"


def _int_in(low: int, high: int, what: str):
    """An argparse type: an integer in [``low``, ``high``] (pipeline.config.bounds), described as ``what``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected {what} in [{low}, {high}], got {value}")
        return value

    return parse


_runs = _int_in(1, bounds.MAX_SEEDS, "a number of runs")  # runs per algorithm: a batch's seeds
_seed = _int_in(0, bounds.MAX_SEED, "a non-negative integer seed")
_evaluations = _int_in(1, MAX_EVALUATIONS, "a number of fitness evaluations")
_replicates = _int_in(1, bounds.MAX_REPLICATES, "a number of replicate swarms")
_workers = _int_in(1, bounds.MAX_WORKERS, "a number of worker processes")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from pipeline.reproduce.runner import EQUAL_EVALUATIONS

    parser.add_argument("--out", metavar="DIR", required=True, type=output_dir, help="output folder (created if missing)")
    parser.add_argument("--runs", type=_runs, default=60, help="independent runs per algorithm (default 60, as the paper)")
    parser.add_argument("--root-seed", type=_seed, default=DEFAULT_ROOT_SEED, help=f"root seed of all runs (default {DEFAULT_ROOT_SEED})")
    parser.add_argument(
        "--budget", choices=("paper", "equal"), default="paper",
        help="paper: each optimizer's iteration count of the paper (Table 3); equal: the same number of fitness evaluations for all",
    )
    parser.add_argument(
        "--evaluations", type=_evaluations, default=EQUAL_EVALUATIONS,
        help=f"fitness evaluations per run with --budget equal (default {EQUAL_EVALUATIONS} = IPSO's 50 particles x 100 iterations)",
    )
    parser.add_argument("--ablation", action="store_true", help="run IPSO with each mechanism switched off in turn instead of the comparison")
    parser.add_argument("--compare", action="store_true",
                        help="run the paper's four algorithms and the CMA-ES reference row (the default unless --ablation or --init-study)")
    parser.add_argument("--init-study", action="store_true", help="the initialization study (paper's Table 1): discrepancy and coverage of initial swarms")
    parser.add_argument("--replicates", type=_replicates, default=500, help="replicate swarms per method in the initialization study (default 500)")
    parser.add_argument("--workers", type=_workers, default=1, help="worker processes (results are identical to --workers 1)")
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO, help=f"scenario file or built-in name (default {DEFAULT_SCENARIO!r}, the paper's set-up)")


def _progress(label: str) -> Progress:
    return Progress(0, label=label, unit="runs")


def run(args: argparse.Namespace) -> int:
    from pipeline.config.scenario import load_scenario
    from pipeline.plots.reproduce import write_experiment_figures
    from pipeline.reproduce.experiment import experiments_to_run, run_experiment, run_init_study, write_experiment_tables

    scenario = load_scenario(args.scenario)  # ConfigError -> exit 2 (before any work)
    for experiment in experiments_to_run(compare=args.compare, ablation=args.ablation, init_study_asked=args.init_study):
        result = run_experiment(scenario, args.scenario, experiment, runs=args.runs, root_seed=args.root_seed, budget=args.budget,
                                evaluations=args.evaluations, workers=args.workers, progress=_progress(experiment))
        files = write_experiment_tables(args.out, result) + write_experiment_figures(args.out, result)
        print(f"{experiment}: wrote {', '.join(files)} to {args.out}")
    if args.init_study:
        files = run_init_study(args.out, scenario, replicates=args.replicates, root_seed=args.root_seed, progress=_progress("init-study"))
        print(f"init-study: wrote {', '.join(files)} to {args.out}")
    return 0
