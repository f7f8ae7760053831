"""The progress display (pipeline/progress.py): a bar on a terminal, a line now and then otherwise."""

from __future__ import annotations

import io

import pytest

from pipeline.flyability.verdict import VERDICTS
from pipeline.progress import Progress, Ticker, compile_phase, is_compile_phase


def test_progress_bar_on_a_terminal_and_lines_otherwise():
    now = [0.0]
    terminal = io.StringIO()
    bar = Progress(4, categories=VERDICTS, stream=terminal, tty=True, clock=lambda: now[0])
    bar.start()
    bar.skip("FLYABLE")
    now[0] = 10.0
    bar.update("ERROR")
    text = terminal.getvalue()
    assert "\r[############............] 2/4 jobs  FLYABLE 1  NOT_FLYABLE 0  ERROR 1" in text and "ETA 20s" in text
    assert "\n" not in text
    bar.finish()
    assert terminal.getvalue().endswith("\n")

    log = io.StringIO()
    lines = Progress(3, categories=VERDICTS, stream=log, tty=False, interval_s=5.0, clock=lambda: now[0])
    lines.start()
    for step in (1.0, 2.0, 7.0):
        now[0] = 10.0 + step
        lines.update("FLYABLE")
    lines.finish()
    rows = log.getvalue().splitlines()
    assert "\r" not in log.getvalue()
    assert rows[0].startswith("batch: 0/3 jobs") and rows[-1].startswith("batch: 3/3 jobs  FLYABLE 3  NOT_FLYABLE 0  ERROR 0")
    assert len(rows) == 2  # start, the update past the 5 s interval; the final line would repeat it


def test_the_callback_form_counts_items_without_categories():
    now = [0.0]
    log = io.StringIO()
    runs = Progress(0, label="compare", unit="runs", stream=log, tty=False, interval_s=5.0, clock=lambda: now[0])
    now[0] = 2.0
    runs(10, 40)
    now[0] = 8.0
    runs(40, 40)
    rows = log.getvalue().splitlines()
    assert rows == ["compare: 10/40 runs  elapsed 2s  ETA 6s", "compare: 40/40 runs  elapsed 8s  ETA 0s"]


class _TimedStream(io.StringIO):
    """Records the fake time of every write."""

    def __init__(self, now):
        super().__init__()
        self.now, self.times = now, []

    def write(self, text):
        self.times.append(self.now[0])
        return super().write(text)


@pytest.mark.parametrize(("tty", "promise_s"), [(True, 2.0), (False, 10.0)])
def test_progress_ticks_while_jobs_run_at_least_every_2_s_on_a_terminal_and_10_s_otherwise(tty, promise_s):
    now = [0.0]
    stream = _TimedStream(now)
    bar = Progress(3, categories=VERDICTS, workers=2, stream=stream, tty=tty, columns=200, clock=lambda: now[0])
    bar.start()
    bar.started("ridge/ipso#0")
    bar.started("hills/abc#0")
    for step in range(1, 121):  # a minute of ticks every 0.5 s, no job finishing
        now[0] = 0.5 * step
        bar.tick({"ridge/ipso#0": f"flying {step // 2} %", "hills/abc#0": "planning"})
    gaps = [b - a for a, b in zip(stream.times, stream.times[1:], strict=False)]
    assert stream.times[-1] >= 59.0 and max(gaps) <= promise_s, gaps
    last = stream.getvalue().replace("\r", "\n").splitlines()[-1]
    assert "elapsed 1m00s" in last and "ridge/ipso#0 flying 60 %" in last and "hills/abc#0 planning" in last


def test_the_eta_comes_from_per_job_times_and_the_workers():
    now = [0.0]
    bar = Progress(10, categories=VERDICTS, workers=2, stream=io.StringIO(), tty=False, clock=lambda: now[0])
    bar.started("a")
    bar.started("b")
    assert bar.eta_s() is None  # no job has finished yet
    now[0] = 30.0
    bar.update("FLYABLE", "a")  # one job took 30 s; b has run 30 s of its expected 30 s
    bar.started("c")
    # 7 queued x 30 s + b (0 s left) + c (30 s left), over 2 workers
    assert bar.eta_s() == (7 * 30.0 + 0.0 + 30.0) / 2
    now[0] = 40.0
    bar.update("NOT_FLYABLE", "b")  # 40 s: the mean is now 35 s
    assert bar.eta_s() == (7 * 35.0 + 25.0) / 2
    assert "ETA 2m15s" in bar.line() and "| c starting" in bar.line()


def test_a_note_gets_its_own_line_and_the_bar_comes_back():
    terminal = io.StringIO()
    bar = Progress(2, categories=VERDICTS, stream=terminal, tty=True, clock=lambda: 0.0, columns=200)
    bar.start()
    bar.note("a worker process died with 2 jobs in flight")
    text = terminal.getvalue()
    assert "\r\x1b[Ka worker process died with 2 jobs in flight\n\r[" in text


def test_the_ticker_calls_tick_with_the_phases_until_stopped():
    ticks, waits = [], []

    def fake_wait(period_s):  # no sleeping: the third wait reports "stopped"
        waits.append(period_s)
        return len(waits) > 2

    ticker = Ticker(ticks.append, lambda: {"job": "reporting"}, period_s=0.5, wait=fake_wait)
    ticker.run()
    assert ticks == [{"job": "reporting"}] * 2 and waits == [0.5] * 3


def test_time_in_a_compile_phase_is_left_out_of_the_eta():
    now = [0.0]
    bar = Progress(4, categories=VERDICTS, workers=1, stream=io.StringIO(), tty=False, clock=lambda: now[0])
    compiling = compile_phase("the NMPC for c172p")
    assert compiling == "compiling the NMPC for c172p (once per machine)" and is_compile_phase(compiling)
    assert is_compile_phase(compile_phase("the NMPC for c172p", waiting=True)) and not is_compile_phase("flying 40 %")
    bar.started("a")
    now[0] = 2.0
    bar.tick({"a": "starting the flight"})
    now[0] = 3.0
    bar.tick({"a": compiling})  # 40 s of compiling, once per machine
    now[0] = 43.0
    bar.tick({"a": "flying 10 %"})
    now[0] = 53.0
    bar.update("FLYABLE", "a")  # 53 s, of which 40 s compiling: the next jobs take 13 s
    assert bar.eta_s() == 3 * 13.0
    bar.started("b")
    now[0] = 56.0
    bar.tick({"b": compile_phase("the NMPC for c172p", waiting=True)})  # waiting on another's compile
    now[0] = 66.0
    assert bar.eta_s() == 2 * 13.0 + (13.0 - 3.0)  # b has run 13 s, 10 s of them waiting: 10 s left
