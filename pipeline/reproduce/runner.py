"""The IPSO paper's experiment (§3) as a runner: independent runs of each optimizer, in parallel.

One *run* is one optimizer (or one IPSO ablation variant) minimizing the scenario's fitness from one
seed. The seed of run ``r`` of algorithm ``a`` is ``derive_seed(root_seed, a, r)`` (:mod:`pipeline.seeds`), so
a run depends on nothing but its seed: serial and parallel execution give identical results, and
adding runs or algorithms never changes the others. The IPSO ablation variants all use the seeds
of ``"ipso"`` (common random numbers: variant and full IPSO start from the same random stream, and
the ``full`` variant reproduces the comparison's IPSO runs).

Budgets: ``budget=None`` is the paper's iteration counts (each optimizer's defaults, Table 3);
an integer is the equal-evaluations mode, every optimizer gets exactly that many fitness
evaluations (initialization and re-initializations included).

Parallelism: the batch's executors (:func:`pipeline.executors.make_executor`): in-process for one
worker, else spawned worker processes whose native thread pools are pinned to one thread. A run
takes about 0.1 s, so runs are sent in chunks. Results are sorted back into (algorithm, run) order.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass, field

import numpy as np

from flightworthy.arrays import readonly as _readonly
from pipeline.config.scenario import load_scenario
from pipeline.executors import make_executor
from pipeline.planning import build_problem
from pipeline.seeds import derive_seed
from planners.optimizer import make_optimizer

ALGORITHMS = ("ipso", "cpso", "abc", "afsa")
# Optimizers beside the paper's four, not in the paper (docs/reference-planners.md): their own rows
# and their own family of tests against IPSO, so the paper's rows and p-values stay as they were.
REFERENCE_ROWS = ("cmaes",)
REFERENCE = "ipso"
ABLATION_REFERENCE = "full"
DISPLAY_NAMES = {"ipso": "IPSO", "cpso": "CPSO", "abc": "ABC", "afsa": "AFSA", "cmaes": "CMA-ES"}
EQUAL_EVALUATIONS = 5000  # IPSO's swarm 50 x T_max 100 (the paper's set-up), for every optimizer

# The paper's Table 4 (60 runs each): mean best fitness and its standard deviation.
PAPER_TABLE4 = {
    "abc": (253.57, 26.83),
    "afsa": (325.59, 47.43),
    "cpso": (191.77, 29.32),
    "ipso": (160.41, 5.05),
}



@dataclass(frozen=True)
class Arm:
    """One column of the experiment: a label, the registry optimizer and its settings."""

    label: str
    optimizer: str
    options: tuple[tuple[str, object], ...] = ()
    seed_label: str | None = None  # label the seeds are derived from (default: ``label``)

    def settings(self) -> dict[str, object]:
        return dict(self.options)


def comparison_arms() -> tuple[Arm, ...]:
    """The paper's four algorithms with their default (Table 3) settings, then the reference rows
    (:data:`REFERENCE_ROWS`, their defaults). Seeds derive from the label, so adding a reference row
    leaves the paper's runs unchanged."""
    return tuple(Arm(name, name) for name in (*ALGORITHMS, *REFERENCE_ROWS))


# IPSO ablation: each mechanism switch of planners.ipso.IPSOSettings turned off in turn.
ABLATION_VARIANTS: dict[str, dict[str, object]] = {
    "full": {},
    "no-halton": {"halton_init": False},  # uniform random initialization, no terrain lift
    "no-adaptive": {"adaptive_parameters": False},  # omega, c1, c2 frozen at their mid-run values
    "no-spiral": {"spiral": False},  # classic attraction terms, no spiral S
    # within the spiral mechanism: (pbest - x) instead of the written (pbest - 2x + x_l)
    "no-prev-position": {"previous_position_term": False},
    "no-laplace": {"laplace": False},  # x <- x + v
    "no-elite": {"elite_reinit": False},  # no elite retention / stagnation response
}


def ablation_arms() -> tuple[Arm, ...]:
    """IPSO with each mechanism switched off in turn, all on the seeds of ``"ipso"``."""
    return tuple(
        Arm(label, "ipso", tuple(sorted(options.items())), seed_label=REFERENCE) for label, options in ABLATION_VARIANTS.items()
    )


@dataclass(frozen=True)
class RunSpec:
    """One run to execute: which arm, which repetition, its seed and its budget."""

    arm: Arm
    run: int
    seed: int
    budget: int | None


def make_specs(arms: Sequence[Arm], runs: int, root_seed: int, budget: int | None) -> list[RunSpec]:
    """Every (arm, run) pair in table order, with its derived seed."""
    if runs < 1:
        raise ValueError("runs must be >= 1")
    return [
        RunSpec(arm, run, derive_seed(root_seed, arm.seed_label or arm.label, run), budget)
        for arm in arms
        for run in range(runs)
    ]


@dataclass(frozen=True)
class RunRecord:
    """The outcome of one run (everything the tables and plots need)."""

    algorithm: str
    run: int
    seed: int
    fitness: float
    length: float
    curvature: float
    climb: float
    collision: float
    evaluations: int
    iterations: int
    wall_s: float
    history_evaluations: np.ndarray
    history_best: np.ndarray
    samples_m: np.ndarray  # (n, 3) best path samples
    waypoints_m: np.ndarray  # (k + 2, 3)
    collision_free: bool = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "collision_free", bool(self.collision == 0.0))
        for name, dtype in (("history_evaluations", np.int64), ("history_best", float), ("samples_m", float), ("waypoints_m", float)):
            object.__setattr__(self, name, _readonly(getattr(self, name), dtype))

    def csv_row(self) -> dict[str, object]:
        """The ``runs.csv`` row (floats with full precision)."""
        return {
            "algorithm": self.algorithm,
            "run": self.run,
            "seed": self.seed,
            "fitness": repr(self.fitness),
            "length": repr(self.length),
            "curvature": repr(self.curvature),
            "climb": repr(self.climb),
            "collision": repr(self.collision),
            "collision_free": int(self.collision_free),
            "evaluations": self.evaluations,
            "wall_s": f"{self.wall_s:.4f}",
        }


def display_name(label: str) -> str:
    """An algorithm's name as the paper writes it (IPSO, CPSO, ...); other labels unchanged."""
    return DISPLAY_NAMES.get(label, label)


CSV_COLUMNS = ("algorithm", "run", "seed", "fitness", "length", "curvature", "climb", "collision", "collision_free", "evaluations", "wall_s")


# ----------------------------------------------------------------------------- one run


_PROBLEMS: dict[str, tuple[object, object]] = {}  # per-process cache: scenario ref -> (fitness, bounds)


def _problem(scenario_ref: str):
    if scenario_ref not in _PROBLEMS:
        scenario = load_scenario(scenario_ref)
        _PROBLEMS[scenario_ref] = build_problem(scenario)
    return _PROBLEMS[scenario_ref]


def execute(spec: RunSpec, scenario_ref: str) -> RunRecord:
    """Run one spec on the scenario; the result depends only on the spec (its seed)."""
    fitness, bounds = _problem(scenario_ref)
    optimizer = make_optimizer(spec.arm.optimizer, spec.arm.settings())
    result = optimizer.minimize(fitness, bounds, rng=np.random.default_rng(spec.seed), budget=spec.budget)
    terms = result.best_terms
    path = result.best_path
    return RunRecord(
        algorithm=spec.arm.label,
        run=spec.run,
        seed=spec.seed,
        fitness=float(result.best_fitness),
        length=float(terms["length"]),
        curvature=float(terms["curvature"]),
        climb=float(terms["climb"]),
        collision=float(terms["collision"]),
        evaluations=int(result.evaluations),
        iterations=int(result.iterations),
        wall_s=float(result.wall_time_s),
        history_evaluations=result.history_evaluations,
        history_best=result.history_best,
        samples_m=path.samples_m,
        waypoints_m=path.waypoints_m,
    )


def execute_chunk(specs: Sequence[RunSpec], scenario_ref: str) -> list[RunRecord]:
    """Run several specs in one task (amortizes the inter-process round trip)."""
    return [execute(spec, scenario_ref) for spec in specs]


# ----------------------------------------------------------------------------- many runs


def _chunks(specs: Sequence[RunSpec], workers: int) -> list[list[RunSpec]]:
    # About 8 tasks per worker: few round trips, still balanced when AFSA runs take longer.
    size = max(1, math.ceil(len(specs) / (8 * max(1, workers))))
    return [list(specs[i : i + size]) for i in range(0, len(specs), size)]


def run_all(
    specs: Sequence[RunSpec],
    scenario_ref: str,
    *,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> list[RunRecord]:
    """Execute every spec, serially (``workers=1``) or in a process pool; returns records in spec order."""
    if workers < 1:
        raise ValueError("workers must be >= 1")
    total, done = len(specs), 0
    records: list[RunRecord] = []
    # the batch's executors: serial in-process, or spawned workers with one native thread each
    with make_executor("serial" if workers == 1 else "process", workers) as pool:
        futures = {pool.submit(execute_chunk, chunk, scenario_ref): len(chunk) for chunk in _chunks(specs, workers)}
        for future in as_completed(futures):
            records.extend(future.result())
            done += futures[future]
            if progress is not None:
                progress(done, total)
    order = {(spec.arm.label, spec.run): i for i, spec in enumerate(specs)}
    return sorted(records, key=lambda record: order[(record.algorithm, record.run)])


def group_by_algorithm(records: Sequence[RunRecord]) -> dict[str, list[RunRecord]]:
    """Records per algorithm label, in first-seen order."""
    groups: dict[str, list[RunRecord]] = {}
    for record in records:
        groups.setdefault(record.algorithm, []).append(record)
    return groups


def best_record(records: Sequence[RunRecord]) -> RunRecord:
    """The run with the lowest final fitness (first one on ties)."""
    return min(records, key=lambda record: record.fitness)


def fitness_samples(groups: Mapping[str, Sequence[RunRecord]]) -> dict[str, np.ndarray]:
    """Final fitness values per algorithm."""
    return {name: np.array([r.fitness for r in records]) for name, records in groups.items()}
