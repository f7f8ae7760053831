"""Executors (pipeline/executors.py): the serial one runs at submit and keeps exceptions; the process pool pins
native threads in its workers."""

from __future__ import annotations

import os

import pytest

from pipeline.executors import SerialExecutor, make_executor
from tests.helpers.batch_testkit import environment_variable


def test_serial_executor_runs_at_submit_and_keeps_exceptions():
    executor = SerialExecutor()
    assert executor.submit(pow, 2, 5).result() == 32
    failed = executor.submit(int, "x")
    assert isinstance(failed.exception(), ValueError)
    executor.shutdown()
    with pytest.raises(RuntimeError):
        executor.submit(pow, 2, 2)


@pytest.mark.slow
def test_process_executor_pins_native_threads():
    executor = make_executor("process", 1)
    try:
        variables = executor.submit(environment_variable, "OMP_NUM_THREADS").result()
        assert variables == "1"
        assert executor.submit(os.getpid).result() != os.getpid()
    finally:
        executor.shutdown()
