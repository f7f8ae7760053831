"""The reference planners against the spline planners on every aircraft-mode built-in scenario.

For each scenario (``pipeline/config/scenarios/*.toml`` with ``[limits] mode = "aircraft"``, or a
built-in suite's with ``--suite``) and each planner, one plan per ``--seeds`` with the scenario's
evaluations (``budget = "equal"``; the ``ompl`` planner runs its own time limits instead): path
length over the straight start-goal distance, the number of violations of the planned check (the
checker's exact-derivative trajectory at 25 m/s, as ``flightworthy plan --report``) and of the
same check of the path read back from ``path.json`` (an arc-length spline through its samples, as
every reader of the file sees it; in the JSON also the sustained ones), the planner's status and
its wall time; for ``ompl`` also
whether it found a path, the search time until it found the path it returned (the trees before it
in full), how many trees it grew and each tree's iterations (in all, and until its first path: a
count that does not depend on the machine's load). ``ompl`` needs the optional extra ``flightworthy[ompl]``;
without it its column is skipped.

    python -m bench.bench_reference_planners [--planners ompl ipso cpso abc afsa cmaes] [--seeds 1]
        [--scenarios NAME ... | --suite hard] [--ompl planner=rrtstar time_s=20 retries=0 ...] [--out FILE]

``--ompl`` sets ``ompl`` options (``planners.ompl_dubins.OMPLSettings``). Writes
``bench/results/reference_planners.json`` (or ``--out``) and prints one Markdown row per scenario
and seed: ``ratio (planned violations / read-back violations)``, for ``ompl`` with the time to its
path, or ``no path`` and the time it searched.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # run as a script: make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.config.batch_file import load_suite
from pipeline.config.scenario import builtin_names, load_scenario
from pipeline.errors import NoPathFound
from pipeline.flyability.checker import check
from pipeline.flyability.trajectory import planned_trajectory, trajectory_from_path
from pipeline.io import write_json_atomic
from pipeline.planning import PlanOutcome, build_problem, plan, read_path_json, write_path_json
from planners.optimizer import make_optimizer

PLANNERS = ("ompl", "ipso", "cpso", "abc", "afsa", "cmaes")
SPEED_MPS = 25.0
OUT = Path(__file__).resolve().parent / "results" / "reference_planners.json"


def measure(scenario, planner: str, seed: int, options: dict[str, object]) -> dict[str, object]:
    """One plan: found, length ratio, planned and read-back violations, status, wall time (and ompl's search)."""
    started = time.perf_counter()
    search: dict[str, object] = {}
    try:
        if planner == "ompl":  # the planner's own record: when it found its path, how many trees
            outcome, search = _ompl(scenario, seed, options)
        elif options:  # as pipeline.planning.plan, with these options
            problem = build_problem(scenario)
            result = make_optimizer(planner, options).minimize(problem.fitness, problem.bounds, rng=np.random.default_rng(seed), budget=5000)
            outcome = PlanOutcome(scenario.name, planner, seed, 5000, result, problem.limits)
        else:
            outcome = plan(scenario, planner=planner, seed=seed, budget="equal", refine="none")
    except NoPathFound as error:
        return {"found": False, "status": error.result.status, "message": str(error), "wall_s": time.perf_counter() - started, **search}
    wall_s = time.perf_counter() - started
    path = outcome.result.best_path
    if path is None:
        return {"found": False, "status": outcome.result.status, "message": outcome.result.message, "wall_s": wall_s, **search}
    checked = check(trajectory_from_path(path.samples_m, SPEED_MPS, d1_m=path.d1_m, d2_m=path.d2_m), outcome.limits, scenario.terrain)
    with tempfile.TemporaryDirectory() as folder:
        back = read_path_json(write_path_json(folder, outcome))
    read_back = check(planned_trajectory(back.waypoints_m, back.samples_m, SPEED_MPS), outcome.limits, scenario.terrain)
    distance_m = float(np.linalg.norm(np.subtract(scenario.goal_m, scenario.start_m)))
    return {"found": True, "length_ratio": path.length_m / distance_m, "violations": len(checked.violations),
            "sustained_violations": len(checked.sustained), "read_back_violations": len(read_back.violations),
            "read_back_sustained": len(read_back.sustained), "status": outcome.result.status, "wall_s": wall_s, **search}


def _ompl(scenario, seed: int, options: dict[str, object]):
    """``ompl``'s plan through its own record (:meth:`planners.ompl_dubins.OMPLPlanner.plan`)."""
    problem = build_problem(scenario)
    planner = make_optimizer("ompl", options or (dict(scenario.planner.options) if scenario.planner.name == "ompl" else {}))
    started = time.perf_counter()
    record = planner.plan(problem.fitness, np.random.default_rng(seed))
    result = planner.result_of(record, problem.fitness, problem.bounds, start_s=started)
    search = {"trees": len(record.searches), "search_s": record.search_s, "first_path_s": record.first_path_s,
              "iterations": [s.iterations for s in record.searches],
              "first_path_iterations": [s.first_path_iterations for s in record.searches]}
    return PlanOutcome(scenario.name, "ompl", seed, None, result, problem.limits), search


def cell(row: dict[str, object]) -> str:
    """One planner's Markdown cell."""
    if not row["found"]:
        return f"no path ({row.get('search_s', row['wall_s']):.1f} s)"
    text = f"{row['length_ratio']:.3f} ({row['violations']}/{row['read_back_violations']})"
    first = row.get("first_path_s")
    return text + (f" {first:.2f} s" if first is not None else "")


def scenario_names(args) -> list[str]:
    if args.suite:
        return list(load_suite(args.suite)[0].scenarios)
    return args.scenarios or builtin_names()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--planners", nargs="+", default=list(PLANNERS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[1])
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--scenarios", nargs="+", default=None, help="default: every aircraft-mode built-in scenario")
    where.add_argument("--suite", default=None, help="the scenarios of a built-in suite (pipeline/config/suites), e.g. hard")
    parser.add_argument("--ompl", nargs="+", default=[], metavar="KEY=VALUE", help="ompl options, e.g. time_s=6 retries=0")
    parser.add_argument("--out", type=Path, default=OUT, help=f"the JSON file (default {OUT.relative_to(OUT.parents[2])})")
    args = parser.parse_args(argv)
    ompl_options = {key: _value(value) for key, _, value in (item.partition("=") for item in args.ompl)}
    planners = [p for p in args.planners if p != "ompl" or importlib.util.find_spec("ompl") is not None]
    results: dict[str, dict[str, object]] = {}
    print("| scenario | seed | " + " | ".join(planners) + " |")
    print("|---|---:|" + "---:|" * len(planners))
    for name in scenario_names(args):
        scenario = load_scenario(name)
        if scenario.limits.mode != "aircraft":
            continue
        for seed in args.seeds:
            row = {planner: measure(scenario, planner, seed, ompl_options if planner == "ompl" else {}) for planner in planners}
            results[f"{name}/{seed}"] = row
            print(f"| {name} | {seed} | " + " | ".join(cell(r) for r in row.values()) + " |", flush=True)
    write_json_atomic(args.out, {"seeds": args.seeds, "ompl_options": ompl_options, "speed_mps": SPEED_MPS,
                                 "runs": {key: {p: {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                                                    for k, v in r.items()} for p, r in row.items()}
                                          for key, row in results.items()}})
    print(args.out)
    return 0


def _value(text: str):
    """An option's value: an int, a float, else the text (``planner=bitstar``)."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


if __name__ == "__main__":
    sys.exit(main())
