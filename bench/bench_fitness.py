"""Fitness evaluations per second: the vectorized PaperFitness vs the scalar oracle, in one run.

The paper's set-up (built-in scenario ``paper``: 20 Gaussian peaks, k = 4 inner waypoints,
n = 100 samples) and a population of 50 random paths. The vectorized fitness evaluates the whole
population in one call; the oracle loops over paths and samples. Both rates come from the same
run, so their ratio is meaningful on any machine; absolute rates are not asserted anywhere.

Run: ``python -m bench.bench_fitness`` (writes ``bench/results/fitness.json``).
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # allow `python bench/bench_fitness.py`
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.config.scenario import load_scenario
from pipeline.io import write_json_atomic
from planners.fitness import PaperFitness
from planners.fitness_oracle import oracle_population
from planners.path import SplineBasis

RESULTS = Path(__file__).resolve().parent / "results" / "fitness.json"


def _rate(evaluate, population: np.ndarray, min_time_s: float) -> dict:
    """Evaluations per second of ``evaluate(population)``, repeated for at least ``min_time_s``."""
    evaluate(population)  # warm-up (imports, caches)
    calls, start = 0, time.perf_counter()
    while True:
        evaluate(population)
        calls += 1
        elapsed = time.perf_counter() - start
        if elapsed >= min_time_s:
            break
    evaluations = calls * len(population)
    return {"evaluations": evaluations, "seconds": elapsed, "evaluations_per_s": evaluations / elapsed}


def run(population_size: int = 50, samples: int = 100, min_time_s: float = 2.0, seed: int = 0) -> dict:
    scenario = load_scenario("paper")
    basis = SplineBasis(inner_waypoints=4, samples=samples)
    fitness = PaperFitness(scenario.terrain, scenario.start_m, scenario.goal_m, basis=basis)
    rng = np.random.default_rng(seed)
    population = rng.uniform([0, 0, 0], [100, 100, scenario.ceiling_m], size=(population_size, 4, 3)).reshape(population_size, 12)
    vectorized = _rate(fitness, population, min_time_s)
    oracle = _rate(lambda X: oracle_population(X, scenario.start_m, scenario.goal_m, scenario.terrain, samples=samples), population, min_time_s)
    oracle = oracle_population(population, scenario.start_m, scenario.goal_m, scenario.terrain, samples=samples)
    agreement = float(np.max(np.abs(fitness(population) / oracle - 1)))
    return {
        "benchmark": "fitness",
        "setup": {"scenario": "paper", "peaks": int(scenario.terrain.peaks.shape[0]), "population": population_size,
                  "inner_waypoints": 4, "samples": samples, "seed": seed},
        "vectorized": vectorized,
        "oracle": oracle,
        "speedup": vectorized["evaluations_per_s"] / oracle["evaluations_per_s"],
        "max_relative_difference": agreement,
        "machine": {"python": platform.python_version(), "numpy": np.__version__, "processor": platform.machine()},
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--population", type=int, default=50)
    parser.add_argument("--samples", type=int, default=100)
    parser.add_argument("--min-time", type=float, default=2.0, help="seconds per measurement")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    result = run(args.population, args.samples, args.min_time)
    print(f"fitness evaluations per second (paper set-up: {result['setup']['peaks']} peaks, P = {args.population}, n = {args.samples})")
    print(f"{'implementation':<28}{'evals':>10}{'seconds':>10}{'evals/s':>14}")
    for name in ("vectorized", "oracle"):
        r = result[name]
        label = "PaperFitness (vectorized)" if name == "vectorized" else "oracle (scalar loops)"
        print(f"{label:<28}{r['evaluations']:>10d}{r['seconds']:>10.2f}{r['evaluations_per_s']:>14,.0f}")
    print(f"speed-up (same run): {result['speedup']:,.0f}x; max relative difference {result['max_relative_difference']:.1e}")
    write_json_atomic(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
