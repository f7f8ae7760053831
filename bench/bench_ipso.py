"""Wall and CPU time of one IPSO run (50 particles x 100 iterations, n = 100 samples, 20 peaks: the
paper's built-in scenario) and its ratio to the same run with the scalar oracle fitness.

The wall time is the run's own clock (``OptimizeResult.wall_time_s``); the CPU time
(``time.process_time`` around the run) leaves out the time the process waited for a core, which on
a shared machine is most of the run-to-run noise.

The oracle (``planners.fitness_oracle.oracle_population``, one path at a time in plain Python) is
~1000x slower, so it runs the same IPSO for ``--oracle-iterations`` iterations (default 5) and its
time is extrapolated per fitness evaluation to the full run's evaluation count; the table says so.
Both are measured in this one process, one after the other. Single thread: BLAS is limited to one
core by the environment variables below (set before numpy is imported).

    python -m bench.bench_ipso [--repeats 7] [--oracle-iterations 5]

Writes ``bench/results/ipso.json``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

if __package__ in (None, ""):  # run as a script: make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.machine import cpu_ticks, steal_share, steal_text  # noqa: E402
from pipeline.config.scenario import load_scenario  # noqa: E402
from pipeline.io import write_json_atomic  # noqa: E402
from pipeline.planning import build_problem  # noqa: E402
from planners.fitness_oracle import oracle_population  # noqa: E402
from planners.ipso import IPSO, IPSOSettings  # noqa: E402


class OracleFitness:
    """The scalar oracle behind the vectorized fitness's interface (terms and path from the fast one)."""

    def __init__(self, fast):
        self.fast = fast
        self.terrain = fast.terrain

    def __call__(self, X):
        b = self.fast.basis
        return oracle_population(X, self.fast.start_m, self.fast.goal_m, self.fast.terrain, inner_waypoints=b.inner_waypoints, samples=b.samples)

    def terms(self, X):
        return self.fast.terms(X)

    def path(self, x):
        return self.fast.path(x)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--oracle-iterations", type=int, default=5)
    args = parser.parse_args(argv)

    scenario = load_scenario("paper")
    fitness, bounds = build_problem(scenario)
    ipso = IPSO(IPSOSettings())
    ipso.minimize(fitness, bounds, rng=np.random.default_rng(0))  # warm-up (imports, caches)

    runs = []
    cpu_times = []
    ticks = cpu_ticks()
    for seed in range(args.repeats):
        cpu_start = time.process_time()
        result = ipso.minimize(fitness, bounds, rng=np.random.default_rng(seed))
        cpu_times.append(time.process_time() - cpu_start)
        runs.append((result.wall_time_s, result.evaluations))
    steal = steal_share(ticks, cpu_ticks())
    times = [t for t, _ in runs]
    evaluations = statistics.median(e for _, e in runs)
    fast_s = statistics.median(times)
    cpu_s = statistics.median(cpu_times)  # CPU time of this process: what "on one core" costs, without waits for the core
    fast_per_eval_s = statistics.median(t / e for t, e in runs)

    # the fitness alone, one population of 50
    X = bounds.uniform(np.random.default_rng(1), 50)
    start = time.perf_counter()
    for _ in range(50):
        fitness(X)
    fitness_50_s = (time.perf_counter() - start) / 50

    oracle_ipso = IPSO(IPSOSettings(iterations=args.oracle_iterations))
    oracle = oracle_ipso.minimize(OracleFitness(fitness), bounds, rng=np.random.default_rng(0))
    oracle_per_eval_s = oracle.wall_time_s / oracle.evaluations
    oracle_full_s = oracle_per_eval_s * evaluations

    rows = [
        (f"IPSO run, vectorized fitness (median of {args.repeats})", f"{fast_s * 1e3:.1f} ms", f"{evaluations:.0f} evaluations"),
        ("  fastest / slowest run", f"{min(times) * 1e3:.1f} / {max(times) * 1e3:.1f} ms", ""),
        ("  CPU time (median; fastest / slowest)", f"{cpu_s * 1e3:.1f} ms", f"{min(cpu_times) * 1e3:.1f} / {max(cpu_times) * 1e3:.1f} ms"),
        ("  machine: CPU steal during the runs", steal_text(steal), "other guests of the hypervisor; a busy host slows every run"),
        ("  per evaluation", f"{fast_per_eval_s * 1e6:.2f} us", ""),
        ("  fitness of one population of 50", f"{fitness_50_s * 1e3:.2f} ms", f"{fitness_50_s / 50 * 1e6:.2f} us per path"),
        (f"IPSO with the scalar oracle ({oracle.evaluations} evaluations measured)", f"{oracle.wall_time_s:.2f} s",
         f"{oracle_per_eval_s * 1e3:.3f} ms per evaluation"),
        ("  extrapolated to the full run", f"{oracle_full_s:.1f} s", f"x {evaluations:.0f} evaluations"),
        ("speed-up vectorized / oracle (per evaluation)", f"{oracle_per_eval_s / fast_per_eval_s:.0f} x", "same run, same process"),
        ("target: one IPSO run < 100 ms on one core", "met" if fast_s < 0.1 else "NOT met",
         "wall median; CPU median " + ("met" if cpu_s < 0.1 else "NOT met") + "; fastest run " + ("met" if min(times) < 0.1 else "NOT met")),
    ]
    width = max(len(r[0]) for r in rows)
    print(f"bench_ipso: scenario {scenario.name} (100 x 100, 20 peaks), 50 particles x 100 iterations, n = 100, k = 4")
    for name, value, note in rows:
        print(f"{name:<{width}}  {value:>16}  {note}")
    out = Path(__file__).resolve().parent / "results" / "ipso.json"
    write_json_atomic(out, {
        "scenario": scenario.name,
        "swarm_size": 50, "iterations": 100, "samples": 100, "waypoints": 4,
        "repeats": args.repeats,
        "run_s": {"median": fast_s, "min": min(times), "max": max(times), "all": times},
        "run_cpu_s": {"median": cpu_s, "min": min(cpu_times), "max": max(cpu_times), "all": cpu_times},
        "steal_share": steal,
        "evaluations": evaluations,
        "per_evaluation_s": fast_per_eval_s,
        "fitness_population_50_s": fitness_50_s,
        "oracle": {"iterations": args.oracle_iterations, "evaluations": oracle.evaluations, "wall_s": oracle.wall_time_s,
                   "per_evaluation_s": oracle_per_eval_s, "extrapolated_full_run_s": oracle_full_s},
        "speedup_per_evaluation": oracle_per_eval_s / fast_per_eval_s,
        "python": platform.python_version(), "numpy": np.__version__, "machine": platform.machine(),
    })
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
