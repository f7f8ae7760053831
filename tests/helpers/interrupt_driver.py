"""Batches that a test interrupts with SIGINT, run one after another in one process (tests/pipeline/batch/test_interrupt.py).

The job kind is real but small (:func:`small_job`): it plans a tiny scenario with cpso or abc (120
evaluations, 3 waypoints, 30 samples), refines the path with the NLP (CasADi and IPOPT: where a Ctrl-C used to vanish),
flies it on the point-mass plant with L1 and checks the flight (no figures), through the batch's own
guard (:func:`pipeline.batch.job.execute_job`). Run as a script it reads one command a line::

    run FOLDER     a batch of the small jobs into FOLDER, resuming what is there
    quit

and prints ``start FOLDER`` when the batch has begun (its lock taken, Ctrl-C handled) and
``end CODE ERRORS SIGNALLED`` when it ended: the exit code the command would have (130 when
interrupted), the number of ERROR reports in the folder, and 1 if a SIGINT reached the process while
the batch ran (seen on Python's wake-up file descriptor, whatever handler the batch installed), else 0.
Starting every batch in one process keeps the interpreter's start-up out of each try::

    python tests/helpers/interrupt_driver.py SCENARIO --executor serial|process|dask [--workers 2] [--dask-cluster]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository, when run as a script

from pipeline.batch.job import JobMetrics, JobResult, execute_job
from pipeline.batch.jobs import JobSpec, expand_jobs, job_scenario
from pipeline.config.batch_file import scenario_batch
from pipeline.errors import EXIT_INTERRUPTED
from pipeline.progress import Silent
from tests.helpers.tiny_scenario import TINY_BODY

SCENARIO = 'name = "interrupted"\n' + TINY_BODY + """[limits]
mode = "aircraft"
[planner]
budget = "equal"
evaluations = 120
waypoints = 3
samples = 30
refine = "nlp"
[controller]
name = "l1"
"""


def write_scenario(folder: Path) -> Path:
    path = Path(folder) / "interrupted.toml"
    path.write_text(SCENARIO)
    return path


def small_jobs(scenario_path: str | Path, seeds: int = 1) -> list[JobSpec]:
    """cpso and abc, ``seeds`` repetitions each, on the small scenario (real jobs, real seeds and keys)."""
    return expand_jobs(scenario_batch([str(scenario_path)]).replace(planners=("cpso", "abc"), seeds=seeds))


def small_body(spec: JobSpec, job_dir: Path, log) -> JobResult:
    """Plan (cpso/abc), refine (IPOPT), fly on the point mass with L1, check: the batch job without JSBSim and figures."""
    from pipeline.config.scenario import load_scenario
    from pipeline.flyability.limits import judging_limits, scenario_limits
    from pipeline.flyability.report import cruise_speed_mps, planned_from
    from pipeline.flyability.trajectory import read_flight_csv
    from pipeline.flying import fly_scenario, write_flight_outputs
    from pipeline.planning import plan, read_path_json, write_path_json
    from pipeline.reporting import CheckRequest, make_check_report

    scenario = job_scenario(load_scenario(spec.scenario_ref), spec)
    outcome = plan(scenario, planner=spec.planner, seed=spec.seed, limits=scenario_limits(scenario))
    write_path_json(job_dir, outcome)
    planned = read_path_json(job_dir / "path.json")
    speed_mps = cruise_speed_mps(scenario)
    flight = fly_scenario(scenario, planned.samples_m, aircraft=spec.aircraft, controller=spec.controller,
                          wind=(spec.wind.speed_mps, math.radians(spec.wind.from_deg)), turbulence=spec.wind.turbulence,
                          seed=spec.seed, plant="point-mass")
    write_flight_outputs(job_dir, flight, plot=False)
    tracking = json.loads((job_dir / "tracking.json").read_text())
    made = make_check_report(CheckRequest(
        terrain=scenario.terrain, limits=judging_limits(scenario), planned=planned_from(planned, speed_mps),
        flown=read_flight_csv(job_dir / "flight.csv"), scenario=scenario, termination=tracking["termination"],
        tracking=tracking, seed=spec.seed, speed_mps=speed_mps, figures=False))
    log.info("small job: %s, refinement %s", made.verdict.verdict, (planned.refinement or {}).get("status"))
    metrics = JobMetrics(verdict=made.verdict.verdict, fitness=planned.fitness["total"], termination=tracking["termination"],
                         refinement=str((planned.refinement or {}).get("status")))
    return JobResult(report=made.report, html=made.html, metrics=metrics)


def small_job(spec: JobSpec, out_root: str):
    """The small job kind (picklable: a module-level function)."""
    return execute_job(spec, out_root, small_body)


def error_reports(folder: Path) -> int:
    return sum(json.loads(p.read_text()).get("verdict") == "ERROR" for p in Path(folder).glob("*/*/seed-*/report.json"))


class _Announce(Silent):
    """Says ``start`` once the batch holds its folder and handles Ctrl-C: the window the test interrupts in."""

    def __init__(self, folder: str) -> None:
        self.folder = folder

    def start(self) -> None:
        print(f"start {self.folder}", flush=True)


def _drained(read_fd: int) -> bytes:
    """The signal numbers Python's C handler wrote to the wake-up pipe since the last call."""
    data = b""
    while True:
        try:
            chunk = os.read(read_fd, 512)
        except BlockingIOError:
            return data
        if not chunk:
            return data
        data += chunk


def _start_cluster(workers: int) -> str:
    """A local Dask cluster that outlives the batches (as a shared scheduler does); its address."""
    import logging

    import distributed

    from pipeline.interrupt import ignore_in_worker

    cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                                       silence_logs=logging.ERROR)
    distributed.Client(cluster).run(ignore_in_worker)  # its workers are in this process group: a Ctrl-C is the batch's
    return cluster.scheduler_address


def main(argv=None) -> int:
    from pipeline.batch.runner import run_batch
    from tests.helpers.interrupt_driver import small_job as job  # by reference: workers import it

    parser = argparse.ArgumentParser()
    parser.add_argument("scenario")
    parser.add_argument("--executor", default="serial")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--dask-cluster", action="store_true",
                        help="with --executor dask: one cluster of this process for every batch, given to them by address")
    args = parser.parse_args(argv)
    jobs = small_jobs(args.scenario)
    address = _start_cluster(args.workers) if args.dask_cluster else None
    # A SIGINT that reaches this process while a batch runs (whatever handler the batch installed)
    # leaves its number here; between batches SIGINT is ignored (a signal sent after a batch had
    # ended is not the test's), so the batch's own handling is all there is.
    read_fd, write_fd = os.pipe()
    os.set_blocking(read_fd, False)
    os.set_blocking(write_fd, False)
    signal.set_wakeup_fd(write_fd)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for line in sys.stdin:
        command, _, folder = line.strip().partition(" ")
        if command == "quit":
            break
        _drained(read_fd)
        code = None
        try:
            code = run_batch(jobs, folder, executor=args.executor, workers=args.workers, dask_address=address, resume=True,
                             job_function=job, scenario_reports=False, progress=_Announce(folder)).exit_code
        except KeyboardInterrupt:  # outside the batch's own handling (taking the lock, after it returned)
            code = EXIT_INTERRUPTED
        signalled = int(bytes([signal.SIGINT]) in _drained(read_fd))
        print(f"end {code} {error_reports(Path(folder))} {signalled}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
