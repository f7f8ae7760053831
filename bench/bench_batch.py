"""Batch throughput: the same real jobs with 1 and 2 worker processes; speed-up and jobs per minute.

    python -m bench.bench_batch [--scenarios open_plains windy_ridge] [--planners ipso cpso] [--seeds 2]

Both runs use the process executor (same spawn and import costs), each into a fresh folder, and
must give the same verdicts. Writes a table to stdout and ``bench/results/batch.json``. The target
on 2 cores is a speed-up of at least 1.8x; it is reported, not asserted.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.machine import cpu_ticks, steal_share, steal_text
from pipeline.batch.jobs import expand_jobs
from pipeline.batch.runner import run_batch
from pipeline.config.batch_file import BatchConfig, resolve_scenario_ref
from pipeline.executors import default_workers
from pipeline.progress import Progress

RESULTS = Path(__file__).resolve().parent / "results" / "batch.json"


def bench_jobs(scenarios: list[str], planners: list[str], seeds: int, root_seed: int = 1):
    config = BatchConfig(
        source="bench", description="", root_seed=root_seed,
        scenarios=tuple(resolve_scenario_ref(s, Path.cwd()) for s in scenarios),
        planners=tuple(planners), seeds=seeds, controllers=None, aircraft=None, winds=None,
    )
    return expand_jobs(config)


def timed_run(jobs, workers: int, out: Path) -> dict:
    ticks = cpu_ticks()
    start = time.perf_counter()
    result = run_batch(jobs, out, executor="process", workers=workers,
                       progress=Progress(len(jobs), stream=io.StringIO(), tty=False), scenario_reports=False)
    wall_s = time.perf_counter() - start
    return {
        "steal_share": steal_share(ticks, cpu_ticks()),
        "workers": workers,
        "jobs": len(jobs),
        "wall_s": wall_s,
        "jobs_per_minute": 60.0 * len(jobs) / wall_s,
        "mean_job_wall_s": sum(s.wall_s for s in result.summaries) / len(result.summaries),
        "mean_job_cpu_s": sum(s.cpu_s for s in result.summaries) / len(result.summaries),
        "verdicts": [s.verdict for s in result.summaries],
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=["open_plains", "windy_ridge"])
    parser.add_argument("--planners", nargs="+", default=["ipso", "cpso"])
    parser.add_argument("--seeds", type=int, default=2)
    args = parser.parse_args(argv)
    jobs = bench_jobs(args.scenarios, args.planners, args.seeds)
    runs = []
    load_before = f"{os.getloadavg()[0]:.2f}"
    with tempfile.TemporaryDirectory(prefix="bench_batch_") as tmp:
        for workers in (1, 2):
            runs.append(timed_run(jobs, workers, Path(tmp) / f"w{workers}"))
    speedup = runs[0]["wall_s"] / runs[1]["wall_s"]
    same = runs[0]["verdicts"] == runs[1]["verdicts"]
    matrix = f"{', '.join(args.scenarios)} x {', '.join(args.planners)} x {args.seeds} seeds"
    print(f"batch throughput: {len(jobs)} jobs ({matrix}), process executor, {default_workers()} cores")
    print(f"{'workers':>8} {'wall (s)':>10} {'jobs/min':>10} {'mean job wall (s)':>18} {'mean job CPU (s)':>17} {'CPU steal':>10}")
    for run in runs:
        steal = steal_text(run["steal_share"])
        print(f"{run['workers']:>8} {run['wall_s']:>10.1f} {run['jobs_per_minute']:>10.1f} {run['mean_job_wall_s']:>18.2f} "
              f"{run['mean_job_cpu_s']:>17.2f} {steal:>10}")
    print(f"load average before / after: {load_before} / {os.getloadavg()[0]:.2f} (other work on the machine lowers the speed-up)")
    print("CPU steal: time the hypervisor gave to other guests; with 2 workers on 2 cores it comes straight off the speed-up")
    print(f"speed-up 2 vs 1 workers: {speedup:.2f}x (target >= 1.8x on 2 cores); same verdicts: {same}")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "benchmark": "batch", "jobs": len(jobs), "scenarios": args.scenarios, "planners": args.planners, "seeds": args.seeds,
        "cores": default_workers(), "python": platform.python_version(), "runs": runs, "speedup": speedup, "same_verdicts": same,
        "load_average_before": float(load_before), "load_average_after": os.getloadavg()[0],
    }
    RESULTS.write_text(json.dumps(payload, indent=2) + "\n")
    print(RESULTS)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
