"""Ctrl-C that always stops (pipeline/interrupt.py): the interrupt is remembered when a library swallows it."""

from __future__ import annotations

import os
import signal

import pytest

from pipeline import interrupt


def _swallowed_sigint() -> None:
    """A SIGINT that the code it lands in catches, as CasADi does during an IPOPT solve."""
    try:
        os.kill(os.getpid(), signal.SIGINT)  # the handler runs as the call returns
        for _ in range(1000):
            pass
    except KeyboardInterrupt:
        pass


def test_a_swallowed_interrupt_is_raised_again_by_check():
    with interrupt.handling():
        assert not interrupt.requested()
        interrupt.check()
        _swallowed_sigint()
        assert interrupt.requested()
        with pytest.raises(KeyboardInterrupt):
            interrupt.check()
    assert not interrupt.requested()  # cleared with the outermost block
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_nested_blocks_share_the_outermost_handler():
    with interrupt.handling():
        handler = signal.getsignal(signal.SIGINT)
        with interrupt.handling():
            assert signal.getsignal(signal.SIGINT) is handler
            _swallowed_sigint()
        assert interrupt.requested()  # the inner block's end clears nothing


def test_a_job_that_swallowed_the_interrupt_is_cancelled_not_reported(tmp_path):
    """Its result (reached after a Ctrl-C a library swallowed) is not the job's, nor is an error it then raised."""
    from pipeline.batch.job import execute_job, job_dir_of
    from tests.helpers.batch_testkit import toy_body, toy_jobs

    spec = toy_jobs(planners=("good",), scenarios=("alpha",), seeds=1)[0]

    def swallowing(body_spec, work, log):
        _swallowed_sigint()
        return toy_body(body_spec, work, log)

    def raising(body_spec, work, log):
        _swallowed_sigint()
        raise RuntimeError("KeyboardInterruptException")  # what CasADi may raise instead

    for body in (swallowing, raising):
        with interrupt.handling(), pytest.raises(KeyboardInterrupt):
            execute_job(spec, tmp_path, body)
        assert not (job_dir_of(spec, tmp_path) / "report.json").exists()


def test_the_cli_exits_130_when_the_interrupt_surfaces_as_another_exception(monkeypatch, capsys):
    from pipeline.cli import main as cli_main
    from pipeline.cli import scenarios

    def run(args):
        _swallowed_sigint()
        raise RuntimeError("NonIpopt_Exception_Thrown")

    monkeypatch.setattr(scenarios, "run", run)
    assert cli_main.main(["scenarios"]) == 130
    assert "interrupted" in capsys.readouterr().err
