"""The reproduction's experiments as one call each: the comparison or the ablation, and the initialization study.

* :func:`experiments_to_run` -- which experiments the flags ask for (the comparison by default);
* :func:`run_experiment` -- the runs of every arm (:mod:`pipeline.reproduce.runner`), with the
  settings record that ``stats.json`` carries and the lines ``table.md`` opens with;
* :func:`write_experiment_tables` -- ``runs.csv``, ``table.csv``, ``table.md``, ``stats.json``
  (the figures are :func:`pipeline.plots.reproduce.write_experiment_figures`);
* :func:`run_init_study` -- the paper's Table 1 study, written as ``init_study.csv`` and ``init_study.md``.

``flightworthy reproduce`` (:mod:`pipeline.cli.reproduce`) parses its arguments and calls these.
"""

from __future__ import annotations

import subprocess
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from pipeline.config.scenario import Scenario
from pipeline.errors import ConfigError
from pipeline.io import write_json_atomic, write_text_atomic
from pipeline.planning import decision_bounds
from pipeline.reproduce import init_study
from pipeline.reproduce import runner as reproduce
from pipeline.reproduce import tables as report
from pipeline.reproduce.runner import Arm, RunRecord

COMPARE = "compare"
ABLATION = "ablation"
TABLE_FILES = ("runs.csv", "table.md", "table.csv", "stats.json")


def budget_text(evaluations: int | None) -> str:
    """How the runs were budgeted, in words (``None``: the paper's iteration counts)."""
    return "paper iteration counts (Table 3)" if evaluations is None else f"equal budget: {evaluations} fitness evaluations per run"


def experiments_to_run(*, compare: bool, ablation: bool, init_study_asked: bool) -> list[str]:
    """The comparison unless only the ablation or only the initialization study is asked for; not both
    experiments into one folder (they write the same files)."""
    experiments = []
    if compare or not (ablation or init_study_asked):
        experiments.append(COMPARE)
    if ablation:
        experiments.append(ABLATION)
    if COMPARE in experiments and ABLATION in experiments:
        raise ConfigError("--compare and --ablation write the same files; run them into different --out folders", key="--ablation")
    return experiments


@dataclass(frozen=True)
class ExperimentResult:
    """One experiment's runs and what its files say about how they were made."""

    experiment: str  # COMPARE or ABLATION
    scenario: Scenario
    runs: int
    budget: int | None  # None: each optimizer's paper iteration count
    arms: tuple[Arm, ...]
    records: tuple[RunRecord, ...]
    settings: Mapping[str, Any] = field(default_factory=dict)  # stats.json's "settings"
    settings_lines: tuple[str, ...] = ()  # the lines table.md opens with

    @property
    def paper(self) -> bool:
        """Whether the tables compare with the paper's Table 4 (the comparison does)."""
        return self.experiment == COMPARE

    @property
    def reference(self) -> str:
        return reproduce.REFERENCE if self.paper else reproduce.ABLATION_REFERENCE

    @property
    def budget_text(self) -> str:
        return budget_text(self.budget)

    def groups(self) -> dict[str, list[RunRecord]]:
        return reproduce.group_by_algorithm(self.records)


def run_experiment(scenario: Scenario, scenario_ref: str, experiment: str, *, runs: int, root_seed: int, budget: str,
                   evaluations: int, workers: int = 1, progress=None) -> ExperimentResult:
    """Every run of the comparison (the paper's four and CMA-ES) or of the IPSO ablation.

    ``budget`` is ``"paper"`` (each optimizer's iteration count) or ``"equal"`` (``evaluations``
    fitness evaluations per run); ``scenario_ref`` is what the worker processes load the scenario by.
    """
    arms = reproduce.ablation_arms() if experiment == ABLATION else reproduce.comparison_arms()
    evaluations_per_run = None if budget == "paper" else evaluations
    specs = reproduce.make_specs(arms, runs, root_seed, evaluations_per_run)
    started = time.monotonic()
    records = reproduce.run_all(specs, scenario_ref, workers=workers, progress=progress)
    elapsed_s = time.monotonic() - started
    settings = {
        "experiment": experiment,
        "scenario": scenario.source,
        "runs": runs,
        "root_seed": root_seed,
        "budget": budget,
        "evaluations": evaluations_per_run,
        "seed_rule": "derive_seed(root_seed, algorithm, run); ablation variants use algorithm 'ipso'",
        "arms": {arm.label: {"optimizer": arm.optimizer, "options": arm.settings()} for arm in arms},
        "workers": workers,
        "wall_time_s": round(elapsed_s, 2),
        "code": code_version(),
    }
    what = "IPSO ablation (each mechanism off in turn)" if experiment == ABLATION else "IPSO against CPSO, ABC and AFSA, and the reference CMA-ES"
    lines = [
        f"{what}; scenario `{scenario.source}`; {runs} runs per algorithm; root seed {root_seed}",
        f"budget: {budget_text(evaluations_per_run)}",
        "evaluations per run (mean): "
        + ", ".join(f"{reproduce.display_name(n)} {sum(r.evaluations for r in g) / len(g):.0f}"
                    for n, g in reproduce.group_by_algorithm(records).items()),
        f"wall time {elapsed_s:.1f} s with {workers} worker(s); code {settings['code']}",
    ]
    if experiment == COMPARE:
        lines.append("paper mean / std: the paper's Table 4 (its own terrain, MATLAB, its iteration counts), shown for reference")
        lines.append("CMA-ES: a reference row, not in the paper (docs/reference-planners.md); in the paper's mode it runs 5050 evaluations")
    return ExperimentResult(experiment, scenario, runs, evaluations_per_run, tuple(arms), tuple(records), settings, tuple(lines))


def write_experiment_tables(out: Path, result: ExperimentResult) -> tuple[str, ...]:
    """``runs.csv``, ``table.csv``, ``table.md`` and ``stats.json`` into ``out``; returns their names."""
    records, reference = result.records, result.reference
    table = report.summaries(records)
    if result.paper:  # the paper's comparisons keep their Holm family; the reference rows get theirs
        tests = report.comparisons(records, reference, others=reproduce.ALGORITHMS)
        reference_tests = report.comparisons(records, reference, others=reproduce.REFERENCE_ROWS)
    else:
        tests, reference_tests = report.comparisons(records, reference), []
    write_text_atomic(out / "runs.csv", report.runs_csv(records))
    write_text_atomic(out / "table.csv", report.table_csv(table, paper=result.paper))
    title = "Reproduction of the IPSO paper's Table 4" if result.paper else "IPSO ablation"
    write_text_atomic(out / "table.md", report.table_markdown(table, tests, title=title, settings_lines=list(result.settings_lines),
                                                              paper=result.paper, reference=reference, reference_tests=reference_tests))
    write_json_atomic(out / "stats.json", report.stats_payload(table, tests, settings=dict(result.settings), paper=result.paper,
                                                               reference=reference, reference_tests=reference_tests))
    return TABLE_FILES


def run_init_study(out: Path, scenario: Scenario, *, replicates: int, root_seed: int, progress=None) -> tuple[str, ...]:
    """The initialization study over IPSO's swarm on the scenario's decision space; writes ``init_study.csv`` and ``.md``."""
    from planners.ipso import IPSOSettings  # noqa: PLC0415 (the planner's defaults: its swarm size and terrain lift)

    defaults = IPSOSettings()
    problem = init_study.InitProblem(decision_bounds(scenario), scenario.terrain, particles=defaults.swarm_size, alpha=defaults.halton_alpha)
    result = init_study.run_init_study(problem, replicates=replicates, root_seed=root_seed, progress=progress)
    settings_lines = [
        f"scenario `{scenario.source}`; root seed {root_seed}; replicate r uses derive_seed(root, 'init-study', r) for every method",
        f"logistic map z <- 4 z (1 - z), z_0 ~ U(0, 1) per coordinate from the replicate's generator; terrain lift alpha = {defaults.halton_alpha}",
    ]
    write_text_atomic(out / "init_study.csv", report.init_study_csv(result))
    write_text_atomic(out / "init_study.md", report.init_study_markdown(result, settings_lines=settings_lines))
    return ("init_study.csv", "init_study.md")


def code_version() -> str:
    """``git describe`` of the source tree when it is a checkout (provenance of the numbers), else the package version."""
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
