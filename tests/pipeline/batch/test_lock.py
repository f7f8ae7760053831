"""One batch per output folder (pipeline/batch/lock.py): the second batch on a folder exits 2 naming the
holder; a stale lock is taken over; the folder then resumes to the results of an uninterrupted run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline.batch.lock import LOCK_NAME, FolderInUse, batch_lock, read_holder
from pipeline.cli.main import main
from tests.helpers import batch_testkit

SCRIPT = Path(batch_testkit.__file__)
HOLD = ("import sys, time\nfrom pipeline.batch.lock import batch_lock\n"
        "with batch_lock(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(60)\n")


def _holding(folder: Path) -> subprocess.Popen:
    """Another process holding ``folder``'s lock (started, lock taken)."""
    process = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline().strip() == "held"
    return process


def test_a_second_holder_is_refused_naming_the_first(tmp_path):
    holder = _holding(tmp_path)
    try:
        with pytest.raises(FolderInUse) as caught, batch_lock(tmp_path):
            pass
        assert f"batch pid {holder.pid} on host" in str(caught.value) and str(tmp_path / LOCK_NAME) in str(caught.value)
    finally:
        holder.kill()
        holder.wait()
    notes = []
    with batch_lock(tmp_path, on_note=notes.append):  # the holder is gone: its lock is stale
        assert read_holder(tmp_path)["pid"] == os.getpid()
        with batch_lock(tmp_path):  # re-entrant within a process
            pass
    assert notes and f"pid {holder.pid}" in notes[0] and "no longer running" in notes[0]
    assert read_holder(tmp_path) == {}  # released: the file stays, empty


def test_the_batch_command_refuses_a_folder_in_use_before_any_job(tmp_path, capsys, tiny_scenario):
    out = tmp_path / "out"
    holder = _holding(out)
    try:
        code = main(["batch", str(tiny_scenario()), "--executor", "serial", "--out", str(out)])
    finally:
        holder.kill()
        holder.wait()
    err = capsys.readouterr().err
    assert code == 2 and f"in use by batch pid {holder.pid}" in err and "jobs from" not in err
    assert not list(out.glob("*/*/seed-*"))


@pytest.mark.slow
def test_two_batches_started_together_one_runs_one_exits_2_then_resume_is_identical(tmp_path, report_set):
    env = {**os.environ, "FW_TESTKIT_SLOW_S": "0.3"}
    reference = tmp_path / "reference"
    subprocess.run([sys.executable, str(SCRIPT), str(reference), "--workers", "2"], env=env, capture_output=True, timeout=180, check=True)
    out = tmp_path / "shared"
    both = [subprocess.Popen([sys.executable, str(SCRIPT), str(out), "--workers", "2"], env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE, text=True) for _ in range(2)]
    ends = [(process.wait(timeout=180), process.stderr.read()) for process in both]
    assert sorted(code for code, _ in ends) == [0, 2], ends
    refused = next(err for code, err in ends if code == 2)
    assert "in use by batch pid" in refused and str(out) in refused
    assert report_set(out) == report_set(reference)
    resumed = subprocess.run([sys.executable, str(SCRIPT), str(out), "--workers", "2", "--resume"], env=env, capture_output=True,
                             timeout=180)
    assert resumed.returncode == 0
    assert report_set(out) == report_set(reference) and len(report_set(out)) == 18


@pytest.mark.slow
def test_a_killed_batch_leaves_a_stale_lock_that_the_next_takes_over(tmp_path, report_set):
    env = {**os.environ, "FW_TESTKIT_SLOW_S": "0.3"}
    out = tmp_path / "out"
    pid = batch_testkit.kill_after_reports(out, 3, "--workers", "2", env=env)
    assert read_holder(out)["pid"] == pid  # the file still names the dead holder
    resumed = subprocess.run([sys.executable, str(SCRIPT), str(out), "--workers", "2", "--resume"], env=env, capture_output=True,
                             text=True, timeout=180)
    assert resumed.returncode == 0, resumed.stderr
    reference = tmp_path / "reference"
    subprocess.run([sys.executable, str(SCRIPT), str(reference), "--workers", "2"], env=env, capture_output=True, timeout=180, check=True)
    assert report_set(out) == report_set(reference)


def test_resume_reruns_a_job_whose_folder_lacks_a_file_of_its_set(tmp_path, report_set):
    import io

    from pipeline.batch.runner import run_batch
    from pipeline.progress import Progress
    from tests.helpers.batch_testkit import toy_job, toy_jobs

    jobs = toy_jobs(planners=("good",), scenarios=("alpha",), seeds=3)

    def run(**kwargs):
        return run_batch(jobs, tmp_path, job_function=toy_job, scenario_reports=False,
                         progress=Progress(len(jobs), stream=io.StringIO(), tty=False), **kwargs)

    run()
    expected = report_set(tmp_path)
    damaged = tmp_path / jobs[1].rel_dir
    assert json.loads((damaged / "report.json").read_text())["batch"]["files"] == ["job.log", "path.json", "report.html", "report.json"]
    (damaged / "path.json").unlink()  # what a second batch on the same folder did to six job folders
    (tmp_path / jobs[2].rel_dir / "job.log").write_text("")
    result = run(resume=True)
    assert result.skipped == 1
    assert (damaged / "path.json").is_file() and report_set(tmp_path) == expected
