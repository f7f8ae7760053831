"""Batch benchmarks: throughput with 1 and 2 workers, and where a job's CPU goes.

    python -m bench.bench_batch [--scenarios open_plains windy_ridge] [--planners ipso cpso] [--seeds 2]
    python -m bench.bench_batch --split [--workers 2] [--keep DIR]
    python -m bench.bench_batch --split-from DIR
    python -m bench.bench_batch --replay DIR [--limit N] [--profile FILE]

Throughput (the default): both runs use the process executor (same spawn and import costs), each
into a fresh folder, and must give the same verdicts; the target on 2 cores is a speed-up of at
least 1.8x, reported, not asserted. Writes ``bench/results/batch.json``.

``--split`` runs the built-in suite in its default configuration (what ``flightworthy batch``
runs) and reports each job's CPU split into plan, fly, check, report (figures and page) and
other (imports on a worker's first job, loading the scenario, writing job.log), read from the
lines each job writes into its ``job.log``; then the suite's total job CPU, the CPU of the
scenario pages and index, and the bytes written. ``--split-from DIR`` reads a batch folder made
earlier (e.g. by another version: logs without the check/report line give "check + report" in
one column). Writes ``bench/results/batch_split.json``.

``--replay DIR`` draws the reports of a finished batch folder again, one job after the other in one
process as a batch worker does (its scenario, path.json, flight.csv and tracking.json read back,
then the job's :func:`pipeline.reporting.make_check_report` call) and prints each job's check and
report CPU with the medians; the first job also pays the report modules' imports and is reported
apart. ``--profile FILE`` writes a ``cProfile`` of the replayed reports (after the first) to FILE.
"""

from __future__ import annotations

import argparse
import cProfile
import csv
import io
import json
import logging
import os
import platform
import re
import statistics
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
SPLIT_RESULTS = RESULTS.with_name("batch_split.json")
# the job.log lines of the phases (pipeline.batch.job, pipeline.reporting)
PHASE_LINES = {
    "plan": re.compile(r"planning took ([0-9.]+) s CPU"),
    "fly": re.compile(r"flying took ([0-9.]+) s CPU"),
    "check": re.compile(r"checks took ([0-9.]+) s CPU"),
    "report": re.compile(r"figures and page ([0-9.]+) s CPU"),
    "check_and_report": re.compile(r"checking and drawing took ([0-9.]+) s CPU"),
}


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


def job_split(job_dir: Path, cpu_s: float) -> dict:
    """One job's CPU by phase from its job.log; ``other`` is the rest of the job's CPU."""
    text = (job_dir / "job.log").read_text(encoding="utf-8")
    found = {name: float(m.group(1)) for name, pattern in PHASE_LINES.items() if (m := pattern.search(text))}
    if "check" in found and "report" in found:
        found.pop("check_and_report", None)
    else:  # a log from before the check/report line: the two in one number
        found.pop("check", None), found.pop("report", None)
    phases = {name: found.get(name) for name in ("plan", "fly", "check", "report", "check_and_report")}
    phases["other"] = cpu_s - sum(v for v in phases.values() if v is not None)
    phases["total"] = cpu_s
    return phases


def folder_bytes(folder: Path, pattern: str) -> list[int]:
    return [p.stat().st_size for p in folder.rglob(pattern)]


def read_split(out: Path) -> dict:
    """The per-job CPU split of a finished batch folder (its summary.csv and job logs)."""
    with (out / "summary.csv").open(encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    jobs = []
    for row in rows:
        job_dir = out / Path(row["report"]).parent
        jobs.append({"job": str(Path(row["report"]).parent), "verdict": row["verdict"],
                     **job_split(job_dir, float(row["cpu_s"]))})
    columns = ("plan", "fly", "check", "report", "check_and_report", "other", "total")
    totals = {c: sum(j[c] for j in jobs if j[c] is not None) if any(j[c] is not None for j in jobs) else None for c in columns}
    medians = {c: statistics.median(j[c] for j in jobs if j[c] is not None) if totals[c] is not None else None for c in columns}
    job_pages = [p.stat().st_size for p in out.glob("*/*/*/report.html")]
    return {
        "folder": str(out), "jobs": jobs, "total_cpu_s": totals, "median_cpu_s": medians,
        "job_page_bytes": {"max": max(job_pages, default=0), "median": statistics.median(job_pages) if job_pages else 0},
        "folder_bytes": sum(folder_bytes(out, "*")),
    }


def run_split(workers: int, out: Path) -> dict:
    """The built-in suite, default configuration, process executor; the batch pages timed apart."""
    from pipeline.batch.report import write_index, write_scenario_reports  # noqa: PLC0415
    from pipeline.config.batch_file import default_suite  # noqa: PLC0415

    jobs = expand_jobs(default_suite())
    start = time.perf_counter()
    result = run_batch(jobs, out, executor="process", workers=workers,
                       progress=Progress(len(jobs), stream=io.StringIO(), tty=False), scenario_reports=False)
    wall_s = time.perf_counter() - start
    pages_cpu = time.process_time()
    write_scenario_reports(out, jobs, result.summaries)
    write_index(out, jobs, result.summaries, interrupted=False)
    return {"wall_s": wall_s, "workers": workers, "batch_pages_cpu_s": time.process_time() - pages_cpu}


def print_split(split: dict) -> None:
    columns = [c for c in ("plan", "fly", "check", "report", "check_and_report", "other", "total")
               if split["total_cpu_s"][c] is not None]
    print(f"{'CPU (s)':<12}" + "".join(f"{c.replace('_and_', ' + '):>18}" for c in columns))
    for label, values in (("suite total", split["total_cpu_s"]), ("job median", split["median_cpu_s"])):
        print(f"{label:<12}" + "".join(f"{values[c]:>18.2f}" for c in columns))
    pages = split["job_page_bytes"]
    print(f"job pages: median {pages['median'] / 1e3:.0f} kB, largest {pages['max'] / 1e3:.0f} kB; "
          f"folder {split['folder_bytes'] / 1e6:.1f} MB")
    if "batch_pages_cpu_s" in split:
        print(f"scenario pages and index: {split['batch_pages_cpu_s']:.2f} s CPU; batch wall {split['wall_s']:.0f} s")


def replay_job(job_dir: Path) -> dict:
    """The report step of one finished job again (pipeline.batch.job.plan_and_fly's make_check_report
    call, from the files the job wrote): its check and report CPU and the page's bytes."""
    from pipeline.batch.job import _refinement_record, has_rows  # noqa: PLC0415
    from pipeline.batch.jobs import JobSpec, job_scenario  # noqa: PLC0415
    from pipeline.batch.links import job_page_links  # noqa: PLC0415
    from pipeline.config.batch_file import WindCase  # noqa: PLC0415
    from pipeline.config.scenario import load_scenario  # noqa: PLC0415
    from pipeline.flyability.limits import judging_limits  # noqa: PLC0415
    from pipeline.flyability.report import cruise_speed_mps, planned_from, planner_summary  # noqa: PLC0415
    from pipeline.flyability.trajectory import read_flight_csv  # noqa: PLC0415
    from pipeline.planning import read_path_json  # noqa: PLC0415
    from pipeline.reporting import CheckRequest, make_check_report  # noqa: PLC0415

    fields = dict(json.loads((job_dir / "report.json").read_text(encoding="utf-8"))["batch"]["job"])
    fields.pop("rel_dir", None)
    spec = JobSpec(**{**fields, "wind": WindCase(**fields["wind"])})
    scenario = job_scenario(load_scenario(spec.scenario_ref), spec)
    speed_mps = cruise_speed_mps(scenario)
    planned_path = read_path_json(job_dir / "path.json")
    planned = planned_from(planned_path, speed_mps)
    tracking = json.loads((job_dir / "tracking.json").read_text(encoding="utf-8"))
    flown = read_flight_csv(job_dir / "flight.csv") if has_rows(job_dir / "flight.csv") else None
    record = _refinement_record(planned_path, scenario, speed_mps)
    handler = _LineCatcher()
    reporting_logger = logging.getLogger("pipeline.reporting")
    reporting_logger.addHandler(handler)
    reporting_logger.setLevel(logging.INFO)
    try:
        made = make_check_report(CheckRequest(
            terrain=scenario.terrain, limits=judging_limits(scenario), planned=planned, flown=flown, scenario=scenario,
            termination=tracking.get("termination"), tracking=tracking, seed=spec.seed,
            planner=planner_summary(planned_path), speed_mps=speed_mps, extra={"refinement": record},
            links=job_page_links(spec.rel_dir),
        ))
    finally:
        reporting_logger.removeHandler(handler)
    found = {name: float(m.group(1)) for name in ("check", "report") if (m := PHASE_LINES[name].search(handler.text))}
    return {"job": spec.rel_dir, **found, "page_bytes": len(made.html.encode("utf-8"))}


class _LineCatcher(logging.Handler):
    def __init__(self) -> None:
        super().__init__(level=logging.INFO)
        self.text = ""

    def emit(self, record: logging.LogRecord) -> None:
        self.text += record.getMessage() + "\n"


def main_replay(args) -> int:
    out = Path(args.replay)
    job_dirs = sorted(p.parent for p in out.glob("*/*/*/flight.csv"))[: args.limit or None]
    if not job_dirs:
        print(f"{out}: no finished job folders (*/*/*/flight.csv)", file=sys.stderr)
        return 2
    first = replay_job(job_dirs[0])  # pays the imports of matplotlib and the report modules
    profiler = cProfile.Profile() if args.profile else None
    if profiler:
        profiler.enable()
    rows = [replay_job(d) for d in job_dirs[1:]]
    if profiler:
        profiler.disable()
        profiler.dump_stats(args.profile)
    print(f"{'job':<58}{'check (s)':>10}{'report (s)':>11}{'page (kB)':>10}")
    for row in [first, *rows]:
        print(f"{row['job']:<58}{row.get('check', 0.0):>10.3f}{row.get('report', 0.0):>11.3f}{row['page_bytes'] / 1e3:>10.0f}")
    measured = rows or [first]
    medians = {k: statistics.median(r.get(k, 0.0) for r in measured) for k in ("check", "report", "page_bytes")}
    print(f"median of {len(measured)} jobs{' after the first' if rows else ''}: check {medians['check']:.3f} s, "
          f"report {medians['report']:.3f} s, check + report "
          f"{statistics.median(r.get('check', 0.0) + r.get('report', 0.0) for r in measured):.3f} s CPU; "
          f"page {medians['page_bytes'] / 1e3:.0f} kB; first job's report {first.get('report', 0.0):.3f} s "
          f"(imports included); load average {os.getloadavg()[0]:.2f}")
    return 0


def main_split(args) -> int:
    if args.split_from:
        split = read_split(Path(args.split_from))
    else:
        with tempfile.TemporaryDirectory(prefix="bench_batch_split_") as tmp:
            out = Path(args.keep) if args.keep else Path(tmp) / "suite"
            ticks = cpu_ticks()
            run = run_split(args.workers, out)
            split = {**read_split(out), **run, "steal_share": steal_share(ticks, cpu_ticks())}
    split.update({"date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()), "python": platform.python_version(),
                  "cores": default_workers(), "load_average": os.getloadavg()[0]})
    print_split(split)
    SPLIT_RESULTS.parent.mkdir(parents=True, exist_ok=True)
    SPLIT_RESULTS.write_text(json.dumps(split, indent=2) + "\n")
    print(SPLIT_RESULTS)
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=["open_plains", "windy_ridge"])
    parser.add_argument("--planners", nargs="+", default=["ipso", "cpso"])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--split", action="store_true", help="the built-in suite's per-job CPU split")
    parser.add_argument("--split-from", metavar="DIR", help="the per-job CPU split of an existing batch folder")
    parser.add_argument("--workers", type=int, default=default_workers(), help="--split: worker processes")
    parser.add_argument("--keep", metavar="DIR", help="--split: run into DIR and keep it")
    parser.add_argument("--replay", metavar="DIR", help="draw the reports of a finished batch folder again, in one process")
    parser.add_argument("--limit", type=int, default=0, help="--replay: the first N jobs only")
    parser.add_argument("--profile", metavar="FILE", help="--replay: write a cProfile of the reports to FILE")
    args = parser.parse_args(argv)
    if args.replay:
        return main_replay(args)
    if args.split or args.split_from:
        return main_split(args)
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
