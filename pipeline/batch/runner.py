"""Batch orchestration: jobs → executor → summaries, resume, Ctrl-C, summary files and exit code.

:func:`run_batch` takes the expanded jobs (see :mod:`pipeline.config.batch_file`), skips the complete
ones on ``resume``, runs the others through :func:`pipeline.executors.run_supervised` (one
submission per job, so a worker death is pinned on its job), and writes ``OUT/summary.csv``,
``OUT/index.html`` and one report per scenario for every job that finished, also after Ctrl-C.
The job function is a parameter so that tests can run the same machinery on tiny job kinds.

It shows nothing itself: the command passes a ``progress`` observer (:class:`pipeline.progress.Progress`),
told when each job starts and ends, when a worker dies, and ticked by a thread every
:data:`TICK_S` with the phases the running jobs write (:func:`pipeline.batch.job.read_phase`).
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import dataclasses
import io
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from pipeline import interrupt
from pipeline.batch.job import JobSummary, error_result, finish_job, read_complete_summary, read_job_summary, read_phase, run_job, write_died_report
from pipeline.batch.jobs import JobSpec
from pipeline.batch.lock import batch_lock
from pipeline.errors import EXIT_INTERRUPTED
from pipeline.executors import WorkerDied, make_executor, run_supervised
from pipeline.flyability.kinds import violation_columns
from pipeline.flyability.verdict import exit_code_for_verdicts
from pipeline.io import write_text_atomic
from pipeline.progress import Silent, Ticker


def summary_columns(*, monte_carlo: bool = False) -> tuple[str, ...]:
    """The columns of ``summary.csv``: a job's settings and results, one column per source and violation kind;
    with ``monte_carlo`` (plans flown N > 1 times) P(FLYABLE) and its interval after the verdict."""
    from pipeline.batch.job import MONTE_CARLO_COLUMNS  # noqa: PLC0415

    return ("scenario", "planner", "controller", "aircraft", "wind", "repetition", "seed", "verdict",
            *(MONTE_CARLO_COLUMNS if monte_carlo else ()), "fitness",
            "path_length_m", *violation_columns(), "cross_track_rms_m", "cross_track_max_m", "min_clearance_m",
            "termination", "wall_s", "cpu_s", "attempts", "report", "error")
TICK_S = 0.5

JobFunction = Callable[[JobSpec, str], JobSummary]


@dataclass(frozen=True)
class BatchResult:
    """What a batch did: the summaries of finished jobs in job order, whether it was interrupted, and
    how often a worker process died with several jobs in flight (those jobs were run again)."""

    summaries: tuple[JobSummary, ...]
    total: int
    skipped: int
    interrupted: bool
    worker_deaths: int = 0

    @property
    def exit_code(self) -> int:
        return exit_code(self.summaries, interrupted=self.interrupted)


def exit_code(summaries: Sequence[JobSummary], *, interrupted: bool = False) -> int:
    """3 if any job is ERROR, else 1 if any is NOT_FLYABLE, else 0 (130 when interrupted)."""
    if interrupted:
        return EXIT_INTERRUPTED
    return exit_code_for_verdicts(s.verdict for s in summaries)


def job_labels(jobs: Sequence[JobSpec]) -> dict[str, str]:
    """Each job's name on the progress line, by ``rel_dir``: ``scenario/planner#repetition``, or with
    controller, aircraft and wind too when the short names would not be unique."""
    short = {spec.rel_dir: f"{spec.scenario}/{spec.planner}#{spec.repetition}" for spec in jobs}
    if len(set(short.values())) == len(short):
        return short
    return {spec.rel_dir: f"{spec.scenario}/{spec.planner}-{spec.controller}-{spec.aircraft}-{spec.wind.name}#{spec.repetition}"
            for spec in jobs}


def run_batch(
    jobs: Sequence[JobSpec],
    out_root: str | Path,
    *,
    executor: str = "serial",
    workers: int = 1,
    dask_address: str | None = None,
    resume: bool = False,
    job_function: JobFunction = run_job,
    progress: Silent | None = None,
    scenario_reports: bool = True,
) -> BatchResult:
    """Run ``jobs`` into ``out_root``; see the module docstring. Never raises for a job's failure."""
    out = Path(out_root).resolve()
    order = {spec.rel_dir: i for i, spec in enumerate(jobs)}
    if len(order) != len(jobs):
        raise ValueError("two jobs share an output folder")
    progress = progress or Silent()
    # one batch per folder, for the batch's life; Ctrl-C always stops it (pipeline/interrupt.py)
    with interrupt.handling(), batch_lock(out, on_note=progress.note):
        return _run_locked(jobs, out, order, executor=executor, workers=workers, dask_address=dask_address, resume=resume,
                           job_function=job_function, progress=progress, scenario_reports=scenario_reports)


def _run_locked(jobs: Sequence[JobSpec], out: Path, order: dict[str, int], *, executor: str, workers: int,
                dask_address: str | None, resume: bool, job_function: JobFunction, progress: Silent,
                scenario_reports: bool) -> BatchResult:
    finished: dict[str, JobSummary] = {}
    todo = []
    for spec in jobs:
        previous = read_complete_summary(spec, out) if resume else None
        if previous is None:
            todo.append(spec)
        else:
            finished[spec.rel_dir] = previous
            progress.skip(previous.verdict)
    skipped = len(finished)
    progress.start()
    labels = job_labels(jobs)
    running: dict[str, JobSpec] = {}  # label -> spec, of the jobs submitted and not finished
    rerun: set[str] = set()
    deaths = [0]
    lock = threading.Lock()

    def submit(pool: cf.Executor, spec: JobSpec) -> cf.Future:
        with lock:
            running[labels[spec.rel_dir]] = spec
        progress.started(labels[spec.rel_dir])
        return pool.submit(job_function, spec, str(out))

    def phases() -> dict[str, str]:
        with lock:
            now_running = dict(running)
        return {label: phase for label, spec in now_running.items() if (phase := read_phase(spec, out))}

    def on_result(spec: JobSpec, summary: JobSummary) -> None:
        if spec.rel_dir in rerun:
            summary = dataclasses.replace(summary, attempts=summary.attempts + 1)
        finished[spec.rel_dir] = summary
        with lock:
            running.pop(labels[spec.rel_dir], None)
        progress.update(summary.verdict, labels[spec.rel_dir])

    def on_death(spec: JobSpec, death: WorkerDied) -> None:
        interrupt.check()  # a worker that a terminal's Ctrl-C ended: the batch is interrupted, the job not ERROR
        progress.note(f"{labels[spec.rel_dir]}: ERROR, {death.message}")
        on_result(spec, write_died_report(spec, out, death.message))

    def on_rerun(specs: list, message: str) -> None:
        deaths[0] += 1
        rerun.update(spec.rel_dir for spec in specs)
        with lock:
            for spec in specs:
                running.pop(labels[spec.rel_dir], None)
        progress.note(f"{message}; running them again one at a time: {', '.join(labels[s.rel_dir] for s in specs)}")

    def on_failure(spec: JobSpec, error: BaseException) -> None:
        interrupt.check()
        message = f"job function raised {type(error).__name__}: {error}"
        on_result(spec, finish_job(spec, out, error_result(spec, message), log_lines=[message], wall_s=0.0))

    def on_wait(count: int) -> None:
        waited.extend(labels[spec.rel_dir] for spec in running.values())
        progress.note(f"interrupted: waiting for the {count} running job{'s' if count != 1 else ''} to finish (a Dask "
                      "scheduler given by address cannot stop them; Ctrl-C again to leave them running there)")

    interrupted, cancelled, waited = False, [], []
    ticker = Ticker(progress.tick, phases, period_s=TICK_S).start()
    try:
        if todo:
            window = 1 if executor == "serial" else workers
            run_supervised(
                todo, submit, lambda: make_executor(executor, workers, dask_address),
                window=window, on_result=on_result, on_death=on_death, on_failure=on_failure, on_rerun=on_rerun,
                on_wait=on_wait,
            )
        interrupted = interrupt.requested()
    except KeyboardInterrupt:
        interrupted = True
        # The first Ctrl-C stops dispatching and cancels the running jobs (their workers stopped, a
        # serial job interrupted): each keeps its earlier folder and runs again with --resume. A job
        # can finish while its worker is being stopped (its files swapped in, its result never
        # received): the summary lists every report on disk.
        with lock:
            unreported = list(running.values())
        for spec in unreported:
            landed = read_job_summary(spec, out)
            if landed is not None:
                finished[spec.rel_dir] = landed
            else:
                cancelled.append(labels[spec.rel_dir])
    finally:
        ticker.stop()
    summaries = tuple(sorted(finished.values(), key=lambda s: order[s.rel_dir]))
    let_finish = [label for label in waited if label not in cancelled]
    progress.finish(_interrupted_text(cancelled, let_finish) if interrupted else "")
    write_batch_outputs(out, jobs, summaries, interrupted=interrupted, scenario_reports=scenario_reports)
    return BatchResult(summaries=summaries, total=len(jobs), skipped=skipped, interrupted=interrupted, worker_deaths=deaths[0])


def _jobs_text(labels: list[str], what: str) -> str:
    shown = ", ".join(labels[:4]) + (", ..." if len(labels) > 4 else "")
    return f"{len(labels)} running job{'s' if len(labels) != 1 else ''} {what} ({shown}); " if labels else ""


def _interrupted_text(cancelled: list[str], let_finish: list[str] = ()) -> str:
    return (f"interrupted: {_jobs_text(list(let_finish), 'let finish')}{_jobs_text(cancelled, 'cancelled')}"
            "the summary covers the finished jobs; run again with --resume")


def write_batch_outputs(out: Path, jobs: Sequence[JobSpec], summaries: Sequence[JobSummary], *, interrupted: bool, scenario_reports: bool = True) -> None:
    """summary.csv, then the per-scenario reports, then index.html (which links to them)."""
    from pipeline.batch import report as batch_report  # noqa: PLC0415 (matplotlib)

    write_text_atomic(out / "summary.csv", summary_csv(summaries))
    if scenario_reports:
        batch_report.write_scenario_reports(out, jobs, summaries)
    batch_report.write_index(out, jobs, summaries, interrupted=interrupted)


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def summary_row(summary: JobSummary) -> dict[str, str]:
    m = summary.metrics
    row = {
        "scenario": summary.scenario, "planner": summary.planner, "controller": summary.controller,
        "aircraft": summary.aircraft, "wind": summary.wind, "repetition": summary.repetition, "seed": summary.seed,
        "verdict": m.verdict, "fitness": m.fitness, "path_length_m": m.path_length_m,
        **{column: summary.violation_count(column) for column in violation_columns()},
        "cross_track_rms_m": m.cross_track_rms_m, "cross_track_max_m": m.cross_track_max_m,
        "min_clearance_m": m.min_clearance_m, "termination": m.termination, "wall_s": round(summary.wall_s, 3), "cpu_s": round(summary.cpu_s, 3),
        "attempts": summary.attempts,
        "report": f"{summary.rel_dir}/report.html", "error": m.error,
        **(m.monte_carlo.cells() if m.monte_carlo is not None else {}),  # an ERROR job's cells stay empty
    }
    return {key: _cell(value) for key, value in row.items()}


def summary_csv(summaries: Sequence[JobSummary]) -> str:
    """One row per finished job, in job order; header first."""
    buffer = io.StringIO()
    columns = summary_columns(monte_carlo=any(s.metrics.monte_carlo is not None for s in summaries))
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for summary in summaries:
        writer.writerow(summary_row(summary))
    return buffer.getvalue()
