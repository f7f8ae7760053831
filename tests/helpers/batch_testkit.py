"""Tiny real job kinds for the batch infrastructure tests (executor seam, crashes, resume).

They run through the same guard as the real job (:func:`pipeline.batch.job.execute_job`); only the body
differs, so what the tests check is the batch machinery: the toy body draws numbers from the job's
seed, and the planner name picks a behaviour: ``good`` (FLYABLE), ``bad`` (NOT_FLYABLE), ``raise``
(an exception), ``die`` (the worker process SIGKILLs itself), ``slow`` (sleeps, for kill tests),
``phased`` (reports the phase ``flying 50 %`` and waits, at most 10 s, until the test sets :data:`PHASE_SEEN`).

Run as a script it is a batch of toy jobs (used by the kill -9 test)::

    python tests/helpers/batch_testkit.py OUT --executor process --workers 2 [--resume] [--slow-s 0.3]
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository, when run as a script

from pipeline.batch.job import JobMetrics, JobResult, execute_job
from pipeline.batch.jobs import JobSpec, settings_key
from pipeline.config.batch_file import WindCase
from pipeline.errors import EXIT_INTERRUPTED, EXIT_USAGE, ConfigError

SLOW_S = float(os.environ.get("FW_TESTKIT_SLOW_S", "0.2"))
PHASE_SEEN = threading.Event()


def toy_jobs(planners=("good", "bad"), scenarios=("alpha", "beta"), seeds: int = 2, root_seed: int = 7, salt: str = "") -> list[JobSpec]:
    """Jobs of the toy kind in a fixed order; ``salt`` changes every settings key (for resume tests)."""
    from pipeline.seeds import derive_seed

    calm = WindCase("calm", 0.0, 0.0, "none")
    jobs = []
    for scenario in scenarios:
        for planner in planners:
            for k in range(seeds):
                seed = derive_seed(root_seed, scenario, planner, "toyctl", "toyplane", calm.name, k)
                key = settings_key({"toy": scenario, "salt": salt}, {"planner": planner, "k": k, "seed": seed})
                jobs.append(JobSpec(scenario=scenario, scenario_ref=f"toy:{scenario}", planner=planner, controller="toyctl",
                                    aircraft="toyplane", wind=calm, repetition=k, root_seed=root_seed, seed=seed, settings_key=key))
    return jobs


def toy_body(spec: JobSpec, job_dir: Path, log) -> JobResult:
    rng = np.random.default_rng(spec.seed)
    behaviour = spec.planner
    if behaviour == "raise":
        raise ValueError(f"toy failure in {spec.rel_dir}")
    if behaviour == "die":
        os.kill(os.getpid(), signal.SIGKILL)
    if behaviour == "slow":
        time.sleep(SLOW_S)
    if behaviour == "phased":
        _show_phase(job_dir)
    samples = rng.normal(size=(20, 3)).cumsum(axis=0)
    from pipeline.io import write_json_atomic

    write_json_atomic(job_dir / "path.json", {"samples_m": samples.tolist(), "seed": spec.seed})
    fitness = float(rng.uniform(1.0, 2.0))
    verdict = "NOT_FLYABLE" if behaviour == "bad" else "FLYABLE"
    violations = (("flown_curvature", 1),) if verdict == "NOT_FLYABLE" else ()
    log.info("toy job: fitness %.6f", fitness)
    metrics = JobMetrics(verdict=verdict, fitness=fitness, path_length_m=float(np.linalg.norm(np.diff(samples, axis=0), axis=1).sum()),
                         violations=violations, cross_track_rms_m=float(rng.uniform()), cross_track_max_m=2.0,
                         min_clearance_m=float(rng.uniform(10, 20)), termination="goal_reached")
    report = {"schema_version": 1, "verdict": verdict, "fitness": fitness, "seed": spec.seed}
    return JobResult(report=report, html=f"<html><body>{verdict}</body></html>\n", metrics=metrics)


def _show_phase(job_dir: Path, timeout_s: float = 10.0) -> None:
    from pipeline.batch.job import PhaseFile

    PhaseFile(job_dir)("flying", 0.5)
    PHASE_SEEN.wait(timeout_s)  # in-process (serial executor): the test's progress sets it


def environment_variable(name: str) -> str | None:
    """Read in a worker process (picklable)."""
    return os.environ.get(name)


def toy_job(spec: JobSpec, out_root: str) -> object:
    """The toy job kind (picklable: a module-level function)."""
    return execute_job(spec, out_root, toy_body)


def kill_after_reports(out: Path, reports: int, *arguments: str, env: dict) -> int:
    """Run this script on ``out`` with ``arguments`` in a session of its own and SIGKILL the whole session
    once ``reports`` job reports exist there (or after 60 s): a batch killed mid-run. Returns its pid."""
    process = subprocess.Popen([sys.executable, __file__, str(out), *arguments], env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 60
    while len(list(out.glob("*/*/seed-*/report.json"))) < reports and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    return process.pid


def main(argv=None) -> int:
    from pipeline.batch.runner import run_batch
    from tests.helpers.batch_testkit import toy_job as job  # by reference: Dask would pickle __main__'s by value

    parser = argparse.ArgumentParser()
    parser.add_argument("out")
    parser.add_argument("--executor", default="process")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--resume", action="store_true")
    args = parser.parse_args(argv)
    jobs = toy_jobs(planners=("slow", "good"), scenarios=("alpha", "beta", "gamma"), seeds=3)
    try:
        result = run_batch(jobs, args.out, executor=args.executor, workers=args.workers, resume=args.resume, job_function=job,
                           scenario_reports=False)
    except ConfigError as error:  # as the command reports it: one line, exit 2 (e.g. the folder is another batch's)
        print(f"batch_testkit: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:  # interrupted outside the jobs (e.g. while the lock is taken)
        return EXIT_INTERRUPTED
    return result.exit_code


if __name__ == "__main__":
    sys.exit(main())
