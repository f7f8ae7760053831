"""Ctrl-C always stops a batch (pipeline/interrupt.py, docs/batch.md "Ctrl-C"): SIGINT at random moments of
real (small) batches on each executor: exit 130 every time, no job ERROR from the signal, and every
interrupted folder resumes to the reports of an uninterrupted run.

The batches run one after another in one driver process (tests/helpers/interrupt_driver.py), so the
interpreter's start-up is paid once per executor; every other SIGINT goes to the driver alone
(``kill -INT``), the others to its whole process group, as a terminal's Ctrl-C does (workers
included). Each try is a fresh batch interrupted once, at a moment drawn uniformly over an
uninterrupted batch's run; the interrupted folders are then resumed here (``--resume``, serial).
``FW_SIGINT_TRIES`` sets the number of interrupts per executor (default 20; a Dask cluster per batch a quarter of it).
"""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pipeline.batch.runner import run_batch
from pipeline.progress import Progress
from tests.helpers import interrupt_driver

pytestmark = pytest.mark.slow

TRIES = int(os.environ.get("FW_SIGINT_TRIES", "20"))
DRIVER = Path(interrupt_driver.__file__)


class Driver:
    """The driver process: ``run(folder)`` starts a batch and returns once it began; ``end()`` its outcome."""

    def __init__(self, scenario: Path, executor: str) -> None:
        kind, _, where = executor.partition("-")
        shared = ["--dask-cluster"] if where == "address" else []
        self.process = subprocess.Popen([sys.executable, str(DRIVER), str(scenario), "--executor", kind, "--workers", "2", *shared],
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                                        start_new_session=True)

    def _line(self) -> str:
        line = self.process.stdout.readline()
        assert line, f"the driver ended (status {self.process.poll()})"
        return line.strip()

    def run(self, folder: Path) -> None:
        self.process.stdin.write(f"run {folder}\n")
        self.process.stdin.flush()
        assert self._line() == f"start {folder}"

    def end(self) -> tuple[int, int, bool]:
        """(exit code, ERROR reports in the folder, whether a SIGINT reached the batch)."""
        word, code, errors, signalled = self._line().split()
        assert word == "end"
        return int(code), int(errors), signalled == "1"

    def interrupt(self, group: bool) -> None:
        if group:
            os.killpg(self.process.pid, signal.SIGINT)
        else:
            os.kill(self.process.pid, signal.SIGINT)

    def close(self) -> None:
        if self.process.poll() is None:
            self.process.stdin.write("quit\n")
            self.process.stdin.flush()
            try:
                self.process.wait(timeout=60)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait()


EXECUTORS = {"serial": TRIES, "process": TRIES, "dask-address": TRIES, "dask-local": max(1, TRIES // 4)}


@pytest.mark.parametrize("executor", list(EXECUTORS))
def test_sigint_at_random_moments_always_stops_and_resumes_identically(tmp_path, report_set, executor):
    """``dask-address``: batches given one running cluster by address (running jobs finish); ``dask-local``:
    each batch its own cluster, as ``--executor dask`` alone (fewer tries: a cluster takes seconds to start)."""
    if executor.startswith("dask"):
        pytest.importorskip("distributed")
    tries = EXECUTORS[executor]
    scenario = interrupt_driver.write_scenario(tmp_path)
    jobs = interrupt_driver.small_jobs(scenario)
    rng = np.random.default_rng(list(EXECUTORS).index(executor))
    driver = Driver(scenario, executor)
    interrupted, late = [], 0
    try:
        windows = []
        for name in ("reference", "warm"):  # the second is the window: the first also pays the imports and caches
            tic = time.monotonic()
            driver.run(tmp_path / name)
            assert driver.end()[:2] == (0, 0)
            windows.append(time.monotonic() - tic)  # an uninterrupted batch, from its start to its end
        reference, window_s = tmp_path / "reference", min(windows)
        while len(interrupted) < tries:
            folder = tmp_path / f"try{len(interrupted) + late}"
            driver.run(folder)
            time.sleep(float(rng.uniform(0.0, 0.9 * window_s)))
            driver.interrupt(group=(len(interrupted) + late) % 2 == 1)
            code, errors, signalled = driver.end()
            assert errors == 0, f"a job ERROR after a SIGINT ({executor}, {folder.name})"
            if not signalled:  # the batch had ended before the signal: not a try
                late += 1
                assert code == 0 and late <= tries, f"{late} batches ended before their SIGINT"
                continue
            assert code == 130, f"exit {code} after a SIGINT ({executor}, {folder.name}): the interrupt was lost"
            interrupted.append(folder)
    finally:
        driver.close()
    expected = report_set(reference)
    assert len(expected) == len(jobs)
    for folder in interrupted:  # --resume: the uninterrupted run's reports
        result = run_batch(jobs, folder, executor="serial", resume=True, job_function=interrupt_driver.small_job,
                           scenario_reports=False, progress=Progress(len(jobs), stream=io.StringIO(), tty=False))
        assert result.exit_code == 0 and not result.interrupted
        assert report_set(folder) == expected, folder.name
    assert len(interrupted) == tries
