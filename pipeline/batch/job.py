"""One batch job: plan, check the plan, fly, check the flight, write the job's files.

Files of a job, in ``OUT/<scenario>/<planner>-<controller>-<aircraft>-<wind>/seed-<k>/``:
``path.json``, ``flight.csv``, ``tracking.json``, ``report.html``, ``job.log`` and, written LAST,
``report.json``: its presence (parsable, with the job's ``settings_key``) marks the job complete,
so a batch killed at any moment and resumed re-runs exactly the jobs that had not finished. A job
that flies its plan N > 1 times (``turbulence_seeds``) has each flight's ``flight.csv``,
``tracking.json`` and its own check (``report.html``, ``report.json``) in ``flights/seed-<k>/``
instead, and its ``report.json`` gives P(FLYABLE) (:mod:`pipeline.batch.monte_carlo`).

A job runs in a staging folder beside its own (``.seed-<k>.staging``) that is swapped into place
whole when its files are written (:func:`pipeline.io.replace_folder`): the job's folder is the
complete earlier set or the complete new one, never a mix, whether the job is killed, the disk
fills up or a file cannot be written (docs/batch.md, "Files written as sets").

:func:`execute_job` is the guard every job kind goes through: it captures log records into
``job.log``, turns any exception into an ``ERROR`` report with the message and traceback, and never
raises (except ``KeyboardInterrupt``); a job whose files cannot be written is ``ERROR`` with the
file named. While it runs, the job's phase (``planning``, ``flying 40 %``, ``reporting``) is in a
small status file of its staging folder (:class:`PhaseFile`, read by the batch's progress).
:func:`run_job` is the real job kind: :func:`plan_and_fly` inside that guard.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pipeline import interrupt
from pipeline.batch.jobs import JobSpec
from pipeline.batch.links import job_page_links
from pipeline.config.scenario import Scenario
from pipeline.errors import ConfigError, NoPathFound
from pipeline.flyability.verdict import ERROR, VERDICTS
from pipeline.inputs import read_json_file
from pipeline.io import (
    REPORT_HTML,
    REPORT_JSON,
    OutputError,
    fresh_staging_folder,
    replace_folder,
    staging_folder,
    write_report_files,
    write_text_atomic,
)

logger = logging.getLogger(__name__)

JOB_LOG = "job.log"
STATUS_FILE = ".phase"  # in the staging folder while the job runs; removed before it is published
STATUS_INTERVAL_S = 1.0  # at most one status write a second (a new phase is written at once): docs/batch.md


@dataclass(frozen=True)
class MonteCarloMetrics:
    """A plan flown N times in turbulence, in brief: its flights, how many were FLYABLE and the worst one
    (whose numbers the job's other metrics are). P(FLYABLE) and its interval follow from the counts."""

    flights: int
    flyable: int
    worst_index: int
    worst_seed: int

    @property
    def p_flyable(self) -> float:
        return self.flyable / self.flights

    @property
    def interval(self) -> tuple[float, float]:
        from pipeline.flyability.probability import wilson_interval  # noqa: PLC0415

        return wilson_interval(self.flyable, self.flights)

    @property
    def worst_folder(self) -> str:
        from pipeline.flyability.probability import flight_folder  # noqa: PLC0415

        return flight_folder(self.worst_index)

    def cells(self) -> dict[str, Any]:
        """The job's cells of :data:`MONTE_CARLO_COLUMNS` in summary.csv."""
        low, high = self.interval
        return dict(zip(MONTE_CARLO_COLUMNS, (self.flights, self.flyable, self.p_flyable, low, high, self.worst_folder)))


# summary.csv's columns of a batch whose plans are flown N > 1 times (after ``verdict``): docs/report-schema.md
MONTE_CARLO_COLUMNS = ("turbulence_seeds", "flyable_flights", "p_flyable", "p_flyable_low", "p_flyable_high", "worst_flight")


@dataclass(frozen=True)
class JobMetrics:
    """The key numbers of a finished job (``None`` where the job did not get that far)."""

    verdict: str
    fitness: float | None = None
    path_length_m: float | None = None
    violations: tuple[tuple[str, int], ...] = ()  # ("flown_curvature", 2): sustained violations by source and kind
    cross_track_rms_m: float | None = None
    cross_track_max_m: float | None = None
    min_clearance_m: float | None = None
    termination: str | None = None
    error: str | None = None
    # refinement (docs/algorithms.md, "Refinement"): the planner's own path judged on the plan alone,
    # the refinement's status ("off" when not refined), and the raw path's and the straight line's lengths
    raw_plan_flyable: bool | None = None
    refinement: str | None = None
    raw_length_m: float | None = None
    straight_m: float | None = None
    monte_carlo: MonteCarloMetrics | None = None  # a plan flown N > 1 times; None: flown once


@dataclass(frozen=True)
class JobResult:
    """What a job body hands to the guard: the report (written as report.json), its HTML and metrics."""

    report: dict
    html: str
    metrics: JobMetrics


@dataclass(frozen=True)
class JobSummary:
    """A finished job in one small, picklable object: the row of summary.csv."""

    scenario: str
    planner: str
    controller: str
    aircraft: str
    wind: str
    repetition: int
    seed: int
    rel_dir: str
    metrics: JobMetrics
    wall_s: float
    cpu_s: float = 0.0  # CPU time of the job's process (the batch's cost; wall time includes waiting)
    attempts: int = 1  # 2 when the job was in flight on a worker that died and was run again

    @property
    def verdict(self) -> str:
        return self.metrics.verdict

    def violation_count(self, column: str) -> int:
        return dict(self.metrics.violations).get(column, 0)

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["metrics"]["violations"] = dict(self.metrics.violations)
        if self.metrics.monte_carlo is None:  # a job that flies once is written as it always was
            del data["metrics"]["monte_carlo"]
        return data

    @classmethod
    def from_dict(cls, data: dict) -> JobSummary:
        metrics = dict(data["metrics"])
        metrics["violations"] = tuple(sorted((str(k), int(v)) for k, v in metrics["violations"].items()))
        if metrics.get("monte_carlo") is not None:
            metrics["monte_carlo"] = MonteCarloMetrics(**metrics["monte_carlo"])
        return cls(**{**data, "metrics": JobMetrics(**metrics)})


JobBody = Callable[[JobSpec, Path, logging.Logger], JobResult]


class _ListHandler(logging.Handler):
    def __init__(self, start: float) -> None:
        super().__init__(level=logging.INFO)
        self.start = start
        self.lines: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.lines.append(f"{record.created - self.start:9.3f}s {record.levelname:<7} {record.name}: {record.getMessage()}")


def job_dir_of(spec: JobSpec, out_root: str | Path) -> Path:
    return Path(out_root) / spec.rel_dir


def _clear_stale(folder: Path) -> None:
    """Remove the status file and the temporaries a killed writer left (``.name.xxx.tmp``)."""
    (folder / STATUS_FILE).unlink(missing_ok=True)
    for leftover in folder.glob(".*.tmp"):
        leftover.unlink(missing_ok=True)


class PhaseFile:
    """The phase of a running job, in ``STATUS_FILE`` of its working folder (best effort: a status
    that cannot be written is skipped). ``clock`` is injectable for tests."""

    def __init__(self, folder: Path, *, clock=time.monotonic) -> None:
        self.path = Path(folder) / STATUS_FILE
        self._clock = clock
        self._last_s = -float("inf")
        self._last_phase = ""

    def __call__(self, phase: str, fraction: float | None = None) -> None:
        now = self._clock()
        if phase == self._last_phase and now - self._last_s < STATUS_INTERVAL_S:
            return
        self._last_phase, self._last_s = phase, now
        text = phase if fraction is None else f"{phase} {100.0 * min(max(fraction, 0.0), 1.0):.0f} %"
        temporary = self.path.with_name(f"{STATUS_FILE}.{os.getpid()}")
        try:  # no fsync: a status needs no durability
            temporary.write_text(text, encoding="utf-8")
            os.replace(temporary, self.path)
        except OSError:
            pass


def read_phase(spec: JobSpec, out_root: str | Path) -> str | None:
    """The phase a running job last wrote, or None (not started, finished, or unreadable)."""
    try:
        return (staging_folder(job_dir_of(spec, out_root)) / STATUS_FILE).read_text(encoding="utf-8").strip() or None
    except (OSError, UnicodeDecodeError):
        return None


def execute_job(spec: JobSpec, out_root: str | Path, body: JobBody) -> JobSummary:
    """Run ``body`` for ``spec`` under the guard described in the module docstring."""
    start_wall = time.time()
    start = time.perf_counter()
    start_cpu = time.process_time()
    try:
        work = fresh_staging_folder(job_dir_of(spec, out_root))
    except OutputError as error:
        return _unwritten(spec, str(error), time.perf_counter() - start)
    handler = _ListHandler(start_wall)
    root = logging.getLogger()
    previous_level = root.level
    root.addHandler(handler)
    root.setLevel(min(previous_level, logging.INFO) if previous_level else logging.INFO)
    job_logger = logging.getLogger("flightworthy.job")
    try:
        job_logger.info("job %s seed %d (root seed %d, repetition %d)", spec.rel_dir, spec.seed, spec.root_seed, spec.repetition)
        try:
            result = body(spec, work, job_logger)
        except Exception as error:  # noqa: BLE001 (every failure becomes an ERROR report)
            interrupt.check()  # after a Ctrl-C, the interrupt surfacing as another exception: cancelled, not ERROR
            job_logger.error("job failed: %s: %s\n%s", type(error).__name__, error, traceback.format_exc())
            result = error_result(spec, f"{type(error).__name__}: {error}", traceback.format_exc())
        interrupt.check()  # a result reached after a swallowed Ctrl-C (an unrefined path) is not this job's
    finally:
        root.removeHandler(handler)
        root.setLevel(previous_level)
    wall_s = time.perf_counter() - start
    cpu_s = time.process_time() - start_cpu
    handler.lines.append(f"{wall_s:9.3f}s INFO    flightworthy.job: verdict {result.metrics.verdict} in {wall_s:.3f} s ({cpu_s:.3f} s CPU)")
    return finish_job(spec, out_root, result, log_lines=handler.lines, wall_s=wall_s, cpu_s=cpu_s)


def finish_job(spec: JobSpec, out_root: str | Path, result: JobResult, *, log_lines: list[str], wall_s: float, cpu_s: float = 0.0) -> JobSummary:
    """Write job.log and report.html, then report.json LAST, in the job's staging folder (made if
    missing), and swap it into place. Never raises for a file that cannot be written: the job is
    then ERROR with the file named, with an ERROR report if that one can be written, else with
    nothing written (its earlier folder intact)."""
    job_dir = job_dir_of(spec, out_root)
    work = staging_folder(job_dir)
    summary = _summary(spec, result.metrics, wall_s, cpu_s)
    try:
        if not work.is_dir():
            work = fresh_staging_folder(job_dir)
        _clear_stale(work)
        _write_job_files(spec, work, summary, result, log_lines)
    except OutputError as error:
        message = str(error)
        logger.error("%s: %s", spec.rel_dir, message)
        summary = _summary(spec, JobMetrics(verdict=ERROR, error=message), wall_s, cpu_s)
        try:  # the report without job.log, so the folder says what happened
            _write_job_files(spec, work, summary, error_result(spec, message), None)
        except OutputError:
            return summary
    try:
        replace_folder(work, job_dir)
    except OutputError as error:
        return _summary(spec, JobMetrics(verdict=ERROR, error=str(error)), wall_s, cpu_s)
    return summary


def _summary(spec: JobSpec, metrics: JobMetrics, wall_s: float, cpu_s: float) -> JobSummary:
    return JobSummary(
        scenario=spec.scenario, planner=spec.planner, controller=spec.controller, aircraft=spec.aircraft,
        wind=spec.wind.name, repetition=spec.repetition, seed=spec.seed, rel_dir=spec.rel_dir,
        metrics=metrics, wall_s=wall_s, cpu_s=cpu_s,
    )


def _unwritten(spec: JobSpec, message: str, wall_s: float) -> JobSummary:
    logger.error("%s: %s", spec.rel_dir, message)
    return _summary(spec, JobMetrics(verdict=ERROR, error=message), wall_s, 0.0)


def _write_job_files(spec: JobSpec, folder: Path, summary: JobSummary, result: JobResult, log_lines: list[str] | None) -> None:
    if log_lines is not None:
        write_text_atomic(folder / JOB_LOG, "\n".join(log_lines) + "\n")
    report = dict(result.report)
    files = sorted({p.name for p in folder.iterdir() if not p.name.startswith(".") and p.is_file()} | {REPORT_HTML, REPORT_JSON})
    report["batch"] = {"settings_key": spec.settings_key, "job": spec.to_dict(), "summary": summary.to_dict(),
                       "files": files}  # the job's file set: --resume re-runs a folder that lacks one
    write_report_files(folder, report, result.html)  # report.json last: the completion marker


def error_result(spec: JobSpec, message: str, details: str = "", *, stage: str = "job") -> JobResult:
    """An ERROR report for a job that failed (an exception, or a worker that died)."""
    try:
        from pipeline.flyability.html import render_html  # noqa: PLC0415
        from pipeline.flyability.report import error_report  # noqa: PLC0415

        report = error_report(message, stage=stage, seed=spec.seed, traceback_text=details or None)
        report["batch"] = {"job": spec.to_dict()}  # the page's title says which job failed (the full record follows)
        page = render_html(report, links=job_page_links(spec.rel_dir))
    except Exception:  # noqa: BLE001 (the report module itself may be what is broken)
        report = {
            "schema_version": 1, "verdict": ERROR, "error": {"stage": stage, "message": message, "traceback": details},
            "violations": {"planned": [], "flown": []}, "tracking": {}, "termination": None, "seed": spec.seed,
        }
        page = _error_html(spec, message, details)
    return JobResult(report=report, html=page, metrics=JobMetrics(verdict=ERROR, error=message))


def _error_html(spec: JobSpec, message: str, details: str) -> str:
    import html  # noqa: PLC0415

    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>ERROR: " + html.escape(spec.rel_dir) + "</title></head>"
        "<body style='font-family:sans-serif'><h1 style='color:#b00'>ERROR</h1>"
        f"<p>Job <code>{html.escape(spec.rel_dir)}</code>, seed {spec.seed}.</p>"
        f"<p><b>{html.escape(message)}</b></p><pre>{html.escape(details)}</pre>"
        "<p>The full log is in <a href='job.log'>job.log</a>.</p></body></html>\n"
    )


def write_died_report(spec: JobSpec, out_root: str | Path, message: str) -> JobSummary:
    """Written by the batch for a job whose worker process died: no code of the job ran to the end.

    The files the job had written (in its staging folder) are kept beside the ERROR report."""
    lines = [f"ERROR   flightworthy.batch: {message}",
             "the worker process running this job died (segfault, out of memory or killed); the other files here, if any, are partial"]
    return finish_job(spec, out_root, error_result(spec, message), log_lines=lines, wall_s=0.0)


def _read_job_report(spec: JobSpec, out_root: str | Path) -> tuple[JobSummary, list] | None:
    """The summary and file set in the job's ``report.json`` if it was written with the same
    settings, else None (missing, broken, other settings, an unknown verdict)."""
    path = job_dir_of(spec, out_root) / REPORT_JSON
    try:
        report = read_json_file(path, what="a job report")  # never a FIFO's endless wait
        batch = report["batch"]
        if batch["settings_key"] != spec.settings_key:
            return None
        summary = JobSummary.from_dict(batch["summary"])
        files = batch.get("files", [REPORT_HTML, REPORT_JSON])  # reports written before the file set was recorded
        if not isinstance(files, list) or not all(isinstance(name, str) for name in files):
            return None
    except (ConfigError, OSError, ValueError, KeyError, TypeError):
        return None
    return (summary, files) if summary.verdict in VERDICTS else None


def read_job_summary(spec: JobSpec, out_root: str | Path) -> JobSummary | None:
    """The summary in the job's ``report.json`` if it was written with the same settings, else None
    (missing, broken, other settings, an unknown verdict)."""
    read = _read_job_report(spec, out_root)
    return read[0] if read is not None else None


def missing_files(spec: JobSpec, out_root: str | Path, files: list[str]) -> list[str]:
    """The names of ``files`` (a report's file set) that are not non-empty regular files in the job's folder."""
    folder = job_dir_of(spec, out_root)
    missing = []
    for name in files:
        path = folder / name
        try:
            if path.parent != folder or not path.is_file() or path.stat().st_size == 0:
                missing.append(name)
        except OSError:
            missing.append(name)
    return missing


def read_complete_summary(spec: JobSpec, out_root: str | Path) -> JobSummary | None:
    """The summary of a completed job with the same settings and its whole file set, or None
    (missing, broken, other settings, ERROR, a file of its set missing or empty)."""
    read = _read_job_report(spec, out_root)
    if read is None or read[0].verdict == ERROR:
        return None  # errors may be transient (a worker killed by the OOM killer): run them again
    summary, files = read
    missing = missing_files(spec, out_root, files)
    if missing:
        logger.warning("%s: its folder lacks %s of its report's file set: run again", spec.rel_dir, ", ".join(missing))
        return None
    return summary


# -------------------------------------------------------------------------------- the real job


def run_job(spec: JobSpec, out_root: str | Path) -> JobSummary:
    """The batch's job: plan → check plan → fly → check flight → files. Never raises."""
    return execute_job(spec, out_root, plan_and_fly)


def plan_and_fly(spec: JobSpec, job_dir: Path, log: logging.Logger) -> JobResult:
    """Plan, check the plan, fly, check the flight, and build the report (raises on failure).

    The planner and the flight both get the job's seed, so ``flightworthy plan/fly --seed SEED``
    reproduces one job alone. The checks read back the files just written (path.json,
    flight.csv, tracking.json): the report is about exactly what is on disk. A planner that found
    no path (:class:`pipeline.errors.NoPathFound`) makes an ERROR report at stage ``planning`` with
    its message; nothing is written or flown.
    """
    # heavy imports (JSBSim, CasADi, matplotlib) only where a job runs
    from pipeline.batch.jobs import job_scenario  # noqa: PLC0415
    from pipeline.config.scenario import load_scenario  # noqa: PLC0415
    from pipeline.flyability.limits import scenario_limits  # noqa: PLC0415
    from pipeline.flyability.report import cruise_speed_mps, planned_from  # noqa: PLC0415
    from pipeline.planning import plan, read_path_json, resolve_budget, write_path_json  # noqa: PLC0415
    from pipeline.reporting import make_check_report, mean_wind_mps, refinement_record  # noqa: PLC0415

    phase = PhaseFile(job_dir)
    phase("planning")
    scenario = job_scenario(load_scenario(spec.scenario_ref), spec)
    limits = scenario_limits(scenario)
    speed_mps = cruise_speed_mps(scenario)

    t0, c0 = time.perf_counter(), time.process_time()
    budget = resolve_budget(scenario, None)  # None: the paper's iteration counts, no fraction known
    try:
        outcome = plan(scenario, planner=spec.planner, seed=spec.seed, limits=limits,
                       callback=lambda p: phase("planning", p.evaluations / budget if budget else None),
                       on_refine=lambda: phase("refining"))
    except NoPathFound as error:  # nothing to fly: ERROR at stage planning, the planner's words as the reason
        log.error("%s (planning took %.2f s)", error, time.perf_counter() - t0)
        return error_result(spec, str(error), stage="planning")
    write_path_json(job_dir, outcome)
    planned_path = read_path_json(job_dir / "path.json")
    log.info("planned with %s: fitness %.6g after %d evaluations (%.2f s)", spec.planner, planned_path.fitness["total"],
             planned_path.evaluations, time.perf_counter() - t0)
    log.info("  planning took %.2f s CPU", time.process_time() - c0)
    wind_mps = mean_wind_mps(scenario)  # the job's wind (job_scenario put it in the scenario), in the map's axes
    planned = planned_from(planned_path, speed_mps, wind_mps)  # timed through the wind: what the flight will meet
    refinement = planned_path.refinement or {}
    if refinement:
        log.info("refinement %s: %s (%s), %.0f m -> %.0f m in %.2f s", refinement.get("method"), refinement.get("status"),
                 refinement.get("message"), refinement.get("raw_length_m", math.nan), refinement.get("length_m", math.nan),
                 refinement.get("wall_time_s", 0.0))

    job = _JobPlan(spec=spec, scenario=scenario, planned_path=planned_path, planned=planned, speed_mps=speed_mps, phase=phase, log=log,
                   wind_mps=wind_mps)
    if spec.monte_carlo is not None:
        return _fly_monte_carlo(job, job_dir)
    flight = _fly(job, job_dir, spec.seed)

    t0, c0 = time.perf_counter(), time.process_time()
    phase("reporting")
    record = refinement_record(planned_path, scenario, speed_mps, job.wind_mps)
    made = make_check_report(_request(job, flight, spec.seed, record, job_page_links(spec.rel_dir)))
    log.info("checked: %s (%s) (%.2f s)", made.verdict.verdict, "; ".join(made.verdict.reasons) or "no violation", time.perf_counter() - t0)
    log.info("  checking and drawing took %.2f s CPU", time.process_time() - c0)
    return JobResult(report=made.report, html=made.html, metrics=_job_metrics(job, made, record))


@dataclass(frozen=True)
class _JobPlan:
    """A job's plan, made and read back, with what its flights need."""

    spec: JobSpec
    scenario: Scenario
    planned_path: Any  # pipeline.planning.PlannedPath, as read back from path.json
    planned: Any  # its trajectory at the cruise speed, through the job's wind
    speed_mps: float
    phase: PhaseFile
    log: logging.Logger
    wind_mps: tuple[float, float, float] | None = None  # the job's steady wind in the map's axes (None: calm)


@dataclass(frozen=True)
class _Flown:
    """A flight as read back from its files: the trajectory (None: it never started), tracking summary, end."""

    flown: Any
    tracking: dict
    termination: str | None


def _fly(job: _JobPlan, folder: Path, seed: int, label: str = "flying") -> _Flown:
    """Fly the plan with ``seed`` into ``folder`` (flight.csv, tracking.json) and read the files back."""
    from pipeline.flyability.trajectory import read_flight_csv  # noqa: PLC0415
    from pipeline.flying import fly_scenario, write_flight_outputs  # noqa: PLC0415

    spec, phase = job.spec, job.phase
    t0, c0 = time.perf_counter(), time.process_time()
    phase("starting the flight")  # the controller is built first (a cold cache compiles the NMPC's QP once)
    nominal_s = max(job.planned.length_m / job.speed_mps, 1.0)  # the flight's expected duration: the fraction shown
    flight = fly_scenario(
        job.scenario, job.planned_path.samples_m, aircraft=spec.aircraft, controller=spec.controller,
        wind=(spec.wind.speed_mps, math.radians(spec.wind.from_deg)), turbulence=spec.wind.turbulence, seed=seed,
        callback=lambda state, command, stats: phase(label, min(state.t_s / nominal_s, 0.99)),
        on_compile=lambda compiling: phase(compiling or "starting the flight"),  # a cold cache: left out of the ETA
    )
    write_flight_outputs(folder, flight, terrain=job.scenario.terrain, plot=False)  # report.html has the figures
    tracking = json.loads((folder / "tracking.json").read_text(encoding="utf-8"))
    termination = tracking.get("termination")
    # a flight that never started (e.g. trim_failed on a too steep first segment) logs no row
    flown = read_flight_csv(folder / "flight.csv") if has_rows(folder / "flight.csv") else None
    job.log.info("flew with %s on %s: %s after %.1f s of flight (%.2f s)", spec.controller, spec.aircraft, termination,
                 flown.duration_s if flown else 0.0, time.perf_counter() - t0)
    job.log.info("  flying took %.2f s CPU", time.process_time() - c0)
    return _Flown(flown=flown, tracking=tracking, termination=termination)


def _request(job: _JobPlan, flight: _Flown, seed: int, record: dict, links):
    """The check of one flight of the job's plan (the report of a job that flies once)."""
    from pipeline.flyability.limits import judging_limits  # noqa: PLC0415
    from pipeline.flyability.report import planned_from, planner_summary  # noqa: PLC0415
    from pipeline.reporting import CheckRequest  # noqa: PLC0415

    return CheckRequest(
        terrain=job.scenario.terrain, limits=judging_limits(job.scenario), planned=job.planned, flown=flight.flown,
        scenario=job.scenario, termination=flight.termination, tracking=flight.tracking, seed=seed,
        planner=planner_summary(job.planned_path), speed_mps=job.speed_mps, extra={"refinement": record}, links=links,
        wind_mps=job.wind_mps,
        planned_calm=planned_from(job.planned_path, job.speed_mps) if job.wind_mps is not None else None,
    )


def _job_metrics(job: _JobPlan, made, record: dict, monte_carlo: MonteCarloMetrics | None = None, verdict: str | None = None) -> JobMetrics:
    """summary.csv's numbers of the job: the flight's (the worst flight's of a plan flown N times)."""
    scenario, planned = job.scenario, job.planned
    metrics = _metrics(made, job.planned_path.fitness["total"], planned.length_m, made.report.get("tracking") or {},
                       made.report.get("termination"))
    return dataclasses.replace(
        metrics, verdict=verdict or metrics.verdict, monte_carlo=monte_carlo,
        raw_plan_flyable=record["raw_planned"]["flyable"], refinement=str(record["status"]),
        raw_length_m=_float_or_none(record.get("raw_length_m", planned.length_m)),
        straight_m=_float_or_none(math.dist(scenario.start_m, scenario.goal_m)),
    )


def _fly_monte_carlo(job: _JobPlan, job_dir: Path) -> JobResult:
    """The plan flown with each of the job's turbulence seeds (:mod:`pipeline.batch.monte_carlo`)."""
    from pipeline.batch.monte_carlo import fly_plan  # noqa: PLC0415
    from pipeline.flyability.probability import flight_folder  # noqa: PLC0415
    from pipeline.reporting import refinement_record  # noqa: PLC0415
    from pipeline.seeds import turbulence_seeds  # noqa: PLC0415

    spec, log = job.spec, job.log
    count = spec.monte_carlo.flights
    record = refinement_record(job.planned_path, job.scenario, job.speed_mps, job.wind_mps)  # the same plan for every flight

    def fly_one(index: int, seed: int, folder: Path):
        log.info("flight %d of %d: turbulence seed %d -> %s", index + 1, count, seed, flight_folder(index))
        flight = _fly(job, folder, seed, label=f"flight {index + 1}/{count}: flying")
        return _request(job, flight, seed, record, job_page_links(f"{spec.rel_dir}/{flight_folder(index)}"))

    t0, c0 = time.perf_counter(), time.process_time()
    made = fly_plan(job_dir, turbulence_seeds(spec.seed, count), fly_one, min_p_flyable=spec.monte_carlo.min_p_flyable,
                    plan_seed=spec.seed, links=job_page_links(spec.rel_dir))
    estimate = made.estimate
    log.info("checked: %s: %s (%.2f s)", estimate.verdict, "; ".join(estimate.reasons()), time.perf_counter() - t0)
    log.info("  %d flights, their checks and the plan's report took %.2f s CPU", count, time.process_time() - c0)
    worst = estimate.worst
    metrics = MonteCarloMetrics(flights=estimate.count, flyable=estimate.flyable, worst_index=worst.index, worst_seed=worst.seed)
    return JobResult(report=made.report, html=made.html,
                     metrics=_job_metrics(job, made.worst, record, monte_carlo=metrics, verdict=estimate.verdict))


def shown_flight_dir(job_dir: Path) -> Path:
    """The folder of the flight a job's report shows: the job's own, or (a plan flown N times) its worst
    flight's, as its ``report.json`` says."""
    try:
        worst = json.loads((job_dir / REPORT_JSON).read_text(encoding="utf-8"))["monte_carlo"]["worst"]["folder"]
    except (OSError, ValueError, KeyError, TypeError):
        return job_dir
    return job_dir / worst if isinstance(worst, str) and worst.startswith("flights/") and ".." not in worst else job_dir


def has_rows(csv_path: Path) -> bool:
    """Whether a flight.csv holds at least one data row (a flight that never started writes its record
    line and the header only)."""
    with csv_path.open(encoding="utf-8") as handle:
        return sum(1 for line in handle if line.strip() and not line.startswith("#")) > 1


def _count_sustained(check_result, source: str) -> list[tuple[str, int]]:
    if check_result is None:
        return []
    counts: dict[str, int] = {}
    for violation in check_result.sustained:
        column = f"{source}_{violation.kind}"
        counts[column] = counts.get(column, 0) + 1
    return list(counts.items())


def _float_or_none(value) -> float | None:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if number == number and abs(number) != float("inf") else None


def _metrics(made, fitness: float, path_length_m: float, tracking: dict, termination) -> JobMetrics:
    violations = tuple(sorted(_count_sustained(made.planned, "planned") + _count_sustained(made.flown, "flown")))
    return JobMetrics(
        verdict=made.verdict.verdict,
        fitness=_float_or_none(fitness),
        path_length_m=_float_or_none(path_length_m),
        violations=violations,
        cross_track_rms_m=_float_or_none(tracking.get("cross_track_rms_m")) if made.flown is not None else None,
        cross_track_max_m=_float_or_none(tracking.get("cross_track_max_m")) if made.flown is not None else None,
        min_clearance_m=_float_or_none(made.flown.min_clearance_m) if made.flown is not None else None,
        termination=None if termination is None else str(termination),
    )
