"""The batch runner (pipeline/batch/runner.py) on a tiny real job kind (tests/helpers/batch_testkit.py): serial,
process and Dask runs alike, crashes, resume, exit codes, kill -9 and Ctrl-C of the whole batch."""

from __future__ import annotations

import contextlib
import csv
import errno
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pipeline.batch.job import read_complete_summary
from pipeline.batch.runner import exit_code, run_batch
from pipeline.errors import EXIT_JOB_ERROR, EXIT_NOT_FLYABLE, EXIT_OK
from pipeline.progress import Progress
from tests.helpers import batch_testkit
from tests.helpers.batch_testkit import toy_job, toy_jobs


def run(jobs, out, **kwargs):
    kwargs.setdefault("progress", Progress(len(jobs), stream=io.StringIO(), tty=False))
    return run_batch(jobs, out, job_function=toy_job, scenario_reports=False, **kwargs)


@pytest.mark.slow
def test_serial_and_process_give_identical_reports(tmp_path, report_set):
    jobs = toy_jobs()
    serial = run(jobs, tmp_path / "serial", executor="serial")
    process = run(jobs, tmp_path / "process", executor="process", workers=2)
    assert [s.rel_dir for s in serial.summaries] == [j.rel_dir for j in jobs]
    assert [s.metrics for s in serial.summaries] == [s.metrics for s in process.summaries]
    assert report_set(tmp_path / "serial") == report_set(tmp_path / "process")
    assert len(report_set(tmp_path / "serial")) == len(jobs)
    csv_serial = (tmp_path / "serial" / "summary.csv").read_text().splitlines()
    csv_process = (tmp_path / "process" / "summary.csv").read_text().splitlines()
    assert len(csv_serial) == len(jobs) + 1
    header = csv_serial[0].split(",")
    timings = {header.index("wall_s"), header.index("cpu_s")}
    drop = lambda lines: [",".join(c for i, c in enumerate(line.split(",")) if i not in timings) for line in lines]  # noqa: E731
    assert drop(csv_serial) == drop(csv_process)


def test_a_raising_job_becomes_error_and_the_others_finish(tmp_path):
    jobs = toy_jobs(planners=("good", "raise"), scenarios=("alpha",), seeds=2)
    result = run(jobs, tmp_path, executor="serial")
    verdicts = {s.rel_dir: s.verdict for s in result.summaries}
    assert len(verdicts) == 4
    assert [verdicts[j.rel_dir] for j in jobs] == ["FLYABLE", "FLYABLE", "ERROR", "ERROR"]
    failed = tmp_path / jobs[2].rel_dir
    report = json.loads((failed / "report.json").read_text())
    assert report["verdict"] == "ERROR" and "toy failure" in report["error"]["message"]
    log = (failed / "job.log").read_text()
    assert "Traceback" in log and "ValueError: toy failure" in log
    assert result.exit_code == EXIT_JOB_ERROR


@pytest.mark.slow
def test_a_killed_worker_is_survived_and_blamed_on_its_job(tmp_path):
    jobs = toy_jobs(planners=("good", "die", "bad"), scenarios=("alpha",), seeds=2)
    terminal = io.StringIO()
    result = run(jobs, tmp_path, executor="process", workers=2, progress=Progress(len(jobs), stream=terminal, tty=False))
    assert "alpha/die#0: ERROR, worker process died" in terminal.getvalue()  # the terminal says so too
    verdicts = [s.verdict for s in result.summaries]
    assert [s.rel_dir for s in result.summaries] == [j.rel_dir for j in jobs]
    assert verdicts == ["FLYABLE", "FLYABLE", "ERROR", "ERROR", "NOT_FLYABLE", "NOT_FLYABLE"]
    for job in jobs[2:4]:
        report = json.loads((tmp_path / job.rel_dir / "report.json").read_text())
        assert report["error"]["message"].startswith("worker process died")
    assert result.exit_code == EXIT_JOB_ERROR
    # the summary says so: the jobs that died have it as their error, the jobs run again count 2 attempts
    rows = list(csv.DictReader((tmp_path / "summary.csv").open()))
    assert [row["error"].startswith("worker process died") for row in rows] == [False, False, True, True, False, False]
    assert all(row["attempts"] in ("1", "2") for row in rows)
    assert (result.worker_deaths > 0) == any(row["attempts"] == "2" for row in rows)


def test_resume_skips_complete_jobs_and_reruns_changed_and_failed_ones(tmp_path):
    jobs = toy_jobs(planners=("good", "raise"), scenarios=("alpha",), seeds=2)
    first = run(jobs, tmp_path, executor="serial")
    assert first.skipped == 0
    # a job whose report was truncated by hand, and a job with other settings, run again
    (tmp_path / jobs[0].rel_dir / "report.json").write_text('{"verdict": "FLY')
    changed = toy_jobs(planners=("good",), scenarios=("alpha",), seeds=2, salt="new")[1]
    jobs2 = [jobs[0], changed, *jobs[2:]]
    assert read_complete_summary(changed, tmp_path) is None
    second = run(jobs2, tmp_path, executor="serial", resume=True)
    assert second.skipped == 0  # the ERROR jobs are re-run too
    third = run(jobs2, tmp_path, executor="serial", resume=True)
    assert third.skipped == 2 and len(third.summaries) == 4
    assert [s.metrics for s in third.summaries] == [s.metrics for s in second.summaries]


def test_exit_codes(tmp_path):
    def summaries(*planners):
        out = tmp_path / "-".join(planners)
        return run(toy_jobs(planners=planners, scenarios=("alpha",), seeds=1), out, executor="serial").summaries

    assert exit_code(summaries("good")) == EXIT_OK
    assert exit_code(summaries("good", "bad")) == EXIT_NOT_FLYABLE
    assert exit_code(summaries("good", "bad", "raise")) == EXIT_JOB_ERROR


@pytest.mark.slow
def test_kill_9_of_the_whole_batch_then_resume_gives_the_identical_set(tmp_path, report_set):
    script = Path(batch_testkit.__file__)
    reference = tmp_path / "reference"
    env = {**os.environ, "FW_TESTKIT_SLOW_S": "0.4"}
    subprocess.run([sys.executable, str(script), str(reference), "--workers", "2"], check=False, env=env, capture_output=True, timeout=120)
    expected = report_set(reference)
    assert len(expected) == 18

    killed = tmp_path / "killed"
    batch_testkit.kill_after_reports(killed, 5, "--workers", "2", env=env)
    partial = len(list(killed.glob("*/*/seed-*/report.json")))
    assert 5 <= partial < 18
    assert not (killed / "summary.csv").exists()
    resumed = subprocess.run([sys.executable, str(script), str(killed), "--workers", "2", "--resume"], env=env, capture_output=True, timeout=120)
    assert resumed.returncode == EXIT_OK
    assert report_set(killed) == expected
    assert not list(killed.rglob("*.tmp"))


@pytest.mark.slow
def test_ctrl_c_keeps_finished_reports_and_writes_the_summary(tmp_path):
    script = Path(batch_testkit.__file__)
    env = {**os.environ, "FW_TESTKIT_SLOW_S": "0.4"}
    process = subprocess.Popen([sys.executable, str(script), str(tmp_path), "--workers", "2"], env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 60
    while len(list(tmp_path.glob("*/*/seed-*/report.json"))) < 4 and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGINT)  # like Ctrl-C on a terminal: the whole process group
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr.decode()
    rows = (tmp_path / "summary.csv").read_text().splitlines()
    finished = list(tmp_path.glob("*/*/seed-*/report.json"))
    assert 4 <= len(finished) < 18
    assert len(rows) - 1 == len(finished)
    assert "Interrupted" in (tmp_path / "index.html").read_text()


def test_a_job_that_lands_during_the_interrupt_is_in_the_summary(tmp_path):
    jobs = toy_jobs(planners=("good", "bad"), scenarios=("alpha",), seeds=2)

    def interrupted_after_the_third(spec, out_root):
        summary = toy_job(spec, out_root)  # its files are written, swapped in whole
        if spec.rel_dir == jobs[2].rel_dir:  # ... and Ctrl-C arrives before its result is received
            raise KeyboardInterrupt
        return summary

    result = run_batch(jobs, tmp_path, job_function=interrupted_after_the_third, scenario_reports=False,
                       progress=Progress(len(jobs), stream=io.StringIO(), tty=False))
    assert result.interrupted and [s.rel_dir for s in result.summaries] == [j.rel_dir for j in jobs[:3]]
    rows = (tmp_path / "summary.csv").read_text().splitlines()
    assert len(rows) - 1 == len(list(tmp_path.glob("*/*/seed-*/report.json"))) == 3


@pytest.mark.slow
def test_a_two_worker_dask_cluster_gives_the_same_reports(tmp_path, report_set):
    pytest.importorskip("distributed")
    jobs = toy_jobs(planners=("good", "bad", "raise"), scenarios=("alpha",), seeds=2)
    serial = run(jobs, tmp_path / "serial", executor="serial")
    dask = run(jobs, tmp_path / "dask", executor="dask", workers=2)
    assert [s.metrics for s in serial.summaries] == [s.metrics for s in dask.summaries]
    assert report_set(tmp_path / "serial") == report_set(tmp_path / "dask")


def _children_by_parent() -> dict[int, list[int]]:
    tree: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rpartition(")")[2].split()
        except OSError:
            continue
        tree.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    return tree


def _descendants(pid: int) -> set[int]:
    tree, found, todo = _children_by_parent(), set(), [pid]
    while todo:
        for child in tree.get(todo.pop(), []):
            found.add(child)
            todo.append(child)
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has exited; only its parent (init here) has not collected it yet


@pytest.mark.slow
@pytest.mark.parametrize("executor", ["process", "dask"])
def test_kill_9_of_the_batch_process_leaves_no_worker_behind(tmp_path, executor):
    if executor == "dask":
        pytest.importorskip("distributed")
    if not Path("/proc/self/stat").exists():
        pytest.skip("needs /proc")
    script = Path(batch_testkit.__file__)
    env = {**os.environ, "FW_TESTKIT_SLOW_S": "2.0"}
    process = subprocess.Popen([sys.executable, str(script), str(tmp_path), "--executor", executor, "--workers", "2"], env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 90
        while not list(tmp_path.glob("*/*/.seed-*.staging")) and time.monotonic() < deadline:
            time.sleep(0.05)  # a worker has started a job: the pool is up
        children = _descendants(process.pid)
        assert len(children) >= 2, children  # the workers (and the resource tracker) are running
        os.kill(process.pid, signal.SIGKILL)  # the batch process alone, not its process group
        process.wait()
        deadline = time.monotonic() + 10
        while any(_alive(pid) for pid in children) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not [pid for pid in children if _alive(pid)]
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)  # whatever the test found alive


def test_a_job_whose_log_cannot_be_written_is_error_and_the_batch_goes_on(tmp_path, monkeypatch):
    from pipeline import io as fio

    real = fio._write_temporary

    def write(target, data):
        if target.name == "job.log" and "bad-" in str(target):
            raise fio._output_error(target, OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))
        return real(target, data)

    monkeypatch.setattr(fio, "_write_temporary", write)
    jobs = toy_jobs(planners=("good", "bad"), scenarios=("alpha",), seeds=2)
    result = run(jobs, tmp_path, executor="serial")
    assert [s.verdict for s in result.summaries] == ["FLYABLE", "FLYABLE", "ERROR", "ERROR"]
    for summary in result.summaries[2:]:
        assert "job.log: cannot write (No space left on device)" in summary.metrics.error
        report = json.loads((tmp_path / summary.rel_dir / "report.json").read_text())  # the ERROR report made it
        assert report["verdict"] == "ERROR" and "job.log" in report["error"]["message"]
    rows = (tmp_path / "summary.csv").read_text().splitlines()
    assert len(rows) == 5 and rows[3].count("ERROR") == 1
    assert not list(tmp_path.rglob(".*.staging")) and not list(tmp_path.rglob("*.tmp"))


def test_a_job_that_cannot_write_its_files_leaves_its_earlier_folder_intact(tmp_path, monkeypatch):
    from pipeline import io as fio

    jobs = toy_jobs(planners=("good",), scenarios=("alpha",), seeds=2)
    run(jobs, tmp_path, executor="serial")
    folder = tmp_path / jobs[1].rel_dir
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    real = fio._write_temporary

    def write(target, data):  # the disk is full once the second job writes its report
        if target.name.startswith("report.") and jobs[1].rel_dir.split("/")[-1] in target.parent.name:
            raise fio._output_error(target, OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))
        return real(target, data)

    monkeypatch.setattr(fio, "_write_temporary", write)
    again = run(jobs, tmp_path, executor="serial")
    assert [s.verdict for s in again.summaries] == ["FLYABLE", "ERROR"]
    assert "No space left on device" in again.summaries[1].metrics.error
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
    assert len((tmp_path / "summary.csv").read_text().splitlines()) == 3


def test_phases_of_running_jobs_reach_the_progress(tmp_path):
    seen = []

    class Recorder(Progress):
        def tick(self, phases=None):
            seen.append(dict(phases or {}))
            if seen[-1]:
                batch_testkit.PHASE_SEEN.set()
            super().tick(phases)

    batch_testkit.PHASE_SEEN.clear()
    jobs = toy_jobs(planners=("phased",), scenarios=("alpha",), seeds=1)
    run(jobs, tmp_path, executor="serial", progress=Recorder(1, stream=io.StringIO(), tty=False))
    assert batch_testkit.PHASE_SEEN.is_set() and {"alpha/phased#0": "flying 50 %"} in seen
    assert not list(tmp_path.rglob(".phase*"))  # the status file does not outlive the job


def test_a_summary_that_cannot_be_written_is_an_output_error_and_the_job_reports_stay(tmp_path, monkeypatch):
    from pipeline import io as fio
    from pipeline.io import OutputError

    real = fio._write_temporary

    def write(target, data):
        if target.name == "summary.csv":
            raise fio._output_error(target, OSError(errno.EROFS, os.strerror(errno.EROFS)))
        return real(target, data)

    monkeypatch.setattr(fio, "_write_temporary", write)
    jobs = toy_jobs(planners=("good",), scenarios=("alpha",), seeds=2)
    with pytest.raises(OutputError, match="summary.csv: cannot write \\(Read-only file system\\)"):
        run(jobs, tmp_path, executor="serial")
    assert all(read_complete_summary(job, tmp_path) is not None for job in jobs)


def test_progress_labels_are_short_unless_that_makes_two_alike():
    from dataclasses import replace

    from pipeline.batch.runner import job_labels

    jobs = toy_jobs(planners=("good",), scenarios=("alpha",), seeds=1)
    assert list(job_labels(jobs).values()) == ["alpha/good#0"]
    other = replace(jobs[0], controller="l1")
    assert sorted(job_labels([jobs[0], other]).values()) == ["alpha/good-l1-toyplane-calm#0", "alpha/good-toyctl-toyplane-calm#0"]
