"""reproduce the IPSO paper's experiment (runs of IPSO, CPSO, ABC, AFSA and the reference CMA-ES; ablation; initialization study)

Writes to ``--out``: ``runs.csv``, ``table.md``, ``table.csv``, ``stats.json``, ``convergence.png``,
``boxplot.png``, ``paths.png`` (comparison, or the IPSO ablation with ``--ablation``), and
``init_study.csv`` / ``init_study.md`` with ``--init-study``. ``--init-study`` alone runs only the
study; add ``--ablation`` or ``--compare`` to run an experiment too.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from pipeline.cli.args import output_dir
from pipeline.config import bounds
from pipeline.errors import ConfigError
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


def _code_version() -> str:
    """``git describe`` of the source tree when it is a checkout (provenance of the numbers), else the package version."""
    import subprocess
    from importlib import metadata

    try:
        described = subprocess.run(
            ["git", "describe", "--always", "--dirty"], cwd=Path(__file__).resolve().parent, capture_output=True, text=True, timeout=5
        )
        if described.returncode == 0 and described.stdout.strip():
            return f"git {described.stdout.strip()}"
    except (OSError, subprocess.SubprocessError):
        pass
    try:
        return f"flightworthy {metadata.version('flightworthy')}"
    except metadata.PackageNotFoundError:
        return "unknown"


def run(args: argparse.Namespace) -> int:
    from pipeline.config.scenario import load_scenario

    scenario = load_scenario(args.scenario)  # ConfigError -> exit 2 (before any work)
    experiments = []
    if args.compare or not (args.ablation or args.init_study):
        experiments.append("compare")
    if args.ablation:
        experiments.append("ablation")
    if "compare" in experiments and "ablation" in experiments:
        raise ConfigError("--compare and --ablation write the same files; run them into different --out folders", key="--ablation")
    for experiment in experiments:
        _run_experiment(args, scenario, experiment)
    if args.init_study:
        _run_init_study(args, scenario)
    return 0


def _run_experiment(args, scenario, experiment: str) -> None:
    from pipeline.io import write_json_atomic, write_text_atomic
    from pipeline.plots import reproduce as plots
    from pipeline.reproduce import runner as reproduce
    from pipeline.reproduce import tables as report

    arms = reproduce.ablation_arms() if experiment == "ablation" else reproduce.comparison_arms()
    reference = reproduce.ABLATION_REFERENCE if experiment == "ablation" else reproduce.REFERENCE
    budget = None if args.budget == "paper" else args.evaluations
    specs = reproduce.make_specs(arms, args.runs, args.root_seed, budget)
    started = time.monotonic()
    records = reproduce.run_all(specs, args.scenario, workers=args.workers, progress=_progress(experiment))
    elapsed_s = time.monotonic() - started

    budget_text = "paper iteration counts (Table 3)" if budget is None else f"equal budget: {budget} fitness evaluations per run"
    what = "IPSO ablation (each mechanism off in turn)" if experiment == "ablation" else "IPSO against CPSO, ABC and AFSA, and the reference CMA-ES"
    settings = {
        "experiment": experiment,
        "scenario": scenario.source,
        "runs": args.runs,
        "root_seed": args.root_seed,
        "budget": args.budget,
        "evaluations": budget,
        "seed_rule": "derive_seed(root_seed, algorithm, run); ablation variants use algorithm 'ipso'",
        "arms": {arm.label: {"optimizer": arm.optimizer, "options": arm.settings()} for arm in arms},
        "workers": args.workers,
        "wall_time_s": round(elapsed_s, 2),
        "code": _code_version(),
    }
    settings_lines = [
        f"{what}; scenario `{scenario.source}`; {args.runs} runs per algorithm; root seed {args.root_seed}",
        f"budget: {budget_text}",
        "evaluations per run (mean): "
        + ", ".join(f"{reproduce.display_name(n)} {sum(r.evaluations for r in g) / len(g):.0f}" for n, g in reproduce.group_by_algorithm(records).items()),
        f"wall time {elapsed_s:.1f} s with {args.workers} worker(s); code {settings['code']}",
    ]
    if experiment == "compare":
        settings_lines.append(
            "paper mean / std: the paper's Table 4 (its own terrain, MATLAB, its iteration counts), shown for reference"
        )
        settings_lines.append(
            "CMA-ES: a reference row, not in the paper (docs/reference-planners.md); in the paper's mode it runs 5050 evaluations"
        )
    table = report.summaries(records)
    if experiment == "compare":  # the paper's comparisons keep their Holm family; the reference rows get theirs
        tests = report.comparisons(records, reference, others=reproduce.ALGORITHMS)
        reference_tests = report.comparisons(records, reference, others=reproduce.REFERENCE_ROWS)
    else:
        tests, reference_tests = report.comparisons(records, reference), []
    out: Path = args.out
    write_text_atomic(out / "runs.csv", report.runs_csv(records))
    write_text_atomic(out / "table.csv", report.table_csv(table, paper=experiment == "compare"))
    title = "Reproduction of the IPSO paper's Table 4" if experiment == "compare" else "IPSO ablation"
    write_text_atomic(
        out / "table.md",
        report.table_markdown(table, tests, title=title, settings_lines=settings_lines, paper=experiment == "compare", reference=reference,
                              reference_tests=reference_tests),
    )
    write_json_atomic(out / "stats.json", report.stats_payload(table, tests, settings=settings, paper=experiment == "compare", reference=reference,
                                                               reference_tests=reference_tests))

    groups = reproduce.group_by_algorithm(records)
    subtitle = f"{scenario.name}, {args.runs} runs each, {budget_text}"
    plots.write_png(out / "convergence.png", plots.convergence_figure(groups, title=f"Convergence ({subtitle})"))
    plots.write_png(out / "boxplot.png", plots.boxplot_figure(groups, title=f"Final best fitness ({subtitle})"))
    best = {name: reproduce.best_record(group) for name, group in groups.items()}
    plots.write_png(
        out / "paths.png",
        plots.paths_figure(
            best, scenario.terrain, start_m=scenario.start_m, goal_m=scenario.goal_m, ceiling_m=scenario.ceiling_m,
            title=f"Best path of each {'variant' if experiment == 'ablation' else 'algorithm'} over {args.runs} runs ({scenario.name}, {budget_text})",
        ),
    )
    print(f"{experiment}: wrote runs.csv, table.md, table.csv, stats.json, convergence.png, boxplot.png, paths.png to {out}")


def _run_init_study(args, scenario) -> None:
    from pipeline.io import write_text_atomic
    from pipeline.planning import decision_bounds
    from pipeline.reproduce import init_study
    from pipeline.reproduce import tables as report
    from planners.ipso import IPSOSettings

    alpha = IPSOSettings().halton_alpha
    problem = init_study.InitProblem(decision_bounds(scenario), scenario.terrain, particles=IPSOSettings().swarm_size, alpha=alpha)
    result = init_study.run_init_study(
        problem, replicates=args.replicates, root_seed=args.root_seed, progress=_progress("init-study")
    )
    settings_lines = [
        f"scenario `{scenario.source}`; root seed {args.root_seed}; replicate r uses derive_seed(root, 'init-study', r) for every method",
        f"logistic map z <- 4 z (1 - z), z_0 ~ U(0, 1) per coordinate from the replicate's generator; terrain lift alpha = {alpha}",
    ]
    write_text_atomic(args.out / "init_study.csv", report.init_study_csv(result))
    write_text_atomic(args.out / "init_study.md", report.init_study_markdown(result, settings_lines=settings_lines))
    print(f"init-study: wrote init_study.csv, init_study.md to {args.out}")
