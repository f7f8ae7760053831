"""NLP refinement per path on the built-in suite's flight scenarios: time, convergence, violations removed, length.

For every scenario of the built-in suite and every planner of the suite, one plan (seed 1, the
scenario's budget) and its refinement (:func:`planners.refine.refine`, the settings ``plan()`` uses).
Reported per path: the planner's time and the refinement's (wall and CPU, and their ratio, from the
same run; the scenario's first refinement also builds the NLP, later ones reuse it), IPOPT's
iterations, the status, the limits the raw and the refined path break (judged by the limits
themselves, :func:`planners.refine.violated_limits`) and both lengths over the straight distance.
Summary: median and p95 refinement time (and the median CPU time of the scenarios' first
refinements), median ratio to the planner's time, convergence rate, the share of converged
refinements that removed every violation and the share
of paths whose flown length is at most the raw one.

Run: ``python -m bench.bench_refine`` (prints a table, writes ``bench/results/refine.json``);
``--suite hard`` measures the hard suite (``bench/results/refine-hard.json``), ``--seeds`` more seeds;
``--scenarios`` / ``--planners`` narrow it.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # allow `python bench/bench_refine.py`
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.machine import cpu_ticks, steal_share
from pipeline.config.batch_file import default_suite, load_suite
from pipeline.config.scenario import load_scenario
from pipeline.flyability.limits import scenario_limits
from pipeline.io import write_json_atomic
from pipeline.planning import plan, refine_problem, refine_settings
from planners.refine import refine, violated_limits

RESULTS = Path(__file__).resolve().parent / "results" / "refine.json"


def measure(name: str, planner: str, seed: int, first: bool) -> dict:
    """Plan ``name`` with ``planner`` and refine the path; the row of the table.

    ``first``: the scenario's first refinement in this process, the one that builds its NLP (later
    ones reuse the solver, :mod:`planners.refine`, as a batch worker's jobs on one scenario do).
    """
    scenario = load_scenario(name)
    limits = scenario_limits(scenario)
    t0, c0 = time.perf_counter(), time.process_time()
    raw = plan(scenario, planner=planner, seed=seed, limits=limits, refine="none").result.best_path
    plan_wall_s, plan_cpu_s = time.perf_counter() - t0, time.process_time() - c0
    problem = refine_problem(scenario, limits)
    c0 = time.process_time()
    result = refine(raw, problem, refine_settings(scenario))
    refine_cpu_s = time.process_time() - c0
    straight_m = math.dist(scenario.start_m, scenario.goal_m)
    return {
        "scenario": name, "planner": planner, "seed": seed, "status": result.status, "converged": result.converged,
        "iterations": result.iterations, "plan_wall_s": plan_wall_s, "plan_cpu_s": plan_cpu_s,
        "refine_wall_s": result.wall_time_s, "refine_cpu_s": refine_cpu_s,
        "raw_violations": violated_limits(raw, problem), "flown_violations": violated_limits(result.path, problem),
        "raw_length_ratio": raw.length_m / straight_m, "flown_length_ratio": result.length_m / straight_m,
        "first_in_scenario": first,
        "start": next((a.start for a in result.attempts if a.feasible and a.length_m == result.refined_length_m), "-"),
        "attempts": [{"start": a.start, "feasible": a.feasible, "iterations": a.iterations, "message": a.message} for a in result.attempts],
        "cause": result.cause,
    }


def summary(rows: list[dict]) -> dict:
    wall = np.array([r["refine_wall_s"] for r in rows])
    cpu = np.array([r["refine_cpu_s"] for r in rows])
    converged = [r for r in rows if r["converged"]]
    return {
        "paths": len(rows),
        "refine_wall_median_s": float(np.median(wall)), "refine_wall_p95_s": float(np.percentile(wall, 95)),
        "refine_cpu_median_s": float(np.median(cpu)), "refine_cpu_p95_s": float(np.percentile(cpu, 95)),
        "refine_cpu_median_first_in_scenario_s": float(np.median([r["refine_cpu_s"] for r in rows if r["first_in_scenario"]])),
        "ratio_to_planner_median": float(np.median([r["refine_wall_s"] / r["plan_wall_s"] for r in rows])),
        "convergence_rate": len(converged) / len(rows),
        "violations_removed_where_converged": (sum(not r["flown_violations"] for r in converged) / len(converged)) if converged else None,
        "raw_paths_with_violations": sum(bool(r["raw_violations"]) for r in rows),
        "shorter_or_equal_rate": sum(r["flown_length_ratio"] <= r["raw_length_ratio"] + 1e-9 for r in rows) / len(rows),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="default", help="the built-in suite whose scenarios and planners are measured")
    parser.add_argument("--scenarios", nargs="+", default=None)
    parser.add_argument("--planners", nargs="+", default=None)
    parser.add_argument("--seed", type=int, default=1, help="the first seed")
    parser.add_argument("--seeds", type=int, default=1, help="seeds per scenario and planner")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    suite = default_suite() if args.suite == "default" else load_suite(args.suite)[0]
    scenarios = args.scenarios or list(suite.scenarios)
    planners = args.planners or list(suite.planners or ())
    out = args.out or (RESULTS if args.suite == "default" else RESULTS.with_name(f"refine-{args.suite}.json"))
    before = cpu_ticks()
    rows = []
    print(f"{'scenario':16s} {'planner':8s} {'seed':>4s} {'status':14s} {'it':>4s} {'plan s':>7s} {'refine s':>8s} {'cpu s':>6s} "
          f"{'raw L/D':>7s} {'L/D':>6s}  raw violations -> after")
    for name in scenarios:
        for planner in planners:
            for seed in range(args.seed, args.seed + args.seeds):
                r = measure(name, planner, seed, first=planner == planners[0] and seed == args.seed)
                rows.append(r)
                print(f"{r['scenario']:16s} {r['planner']:8s} {seed:4d} {r['status']:14s} {r['iterations']:4d} {r['plan_wall_s']:7.2f} "
                      f"{r['refine_wall_s']:8.2f} {r['refine_cpu_s']:6.2f} {r['raw_length_ratio']:7.3f} {r['flown_length_ratio']:6.3f}  "
                      f"{len(r['raw_violations'])} -> {len(r['flown_violations'])}  {r['start']}", flush=True)
    result = {"rows": rows, "summary": summary(rows), "cpu_steal_share": steal_share(before, cpu_ticks())}
    for key, value in result["summary"].items():
        print(f"{key:36s} {value:.3f}" if isinstance(value, float) else f"{key:36s} {value}")
    write_json_atomic(out, result)
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
