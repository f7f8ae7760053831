"""The progress display (pipeline/progress.py): a bar on a terminal, a line now and then otherwise."""

from __future__ import annotations

import io

from pipeline.flyability.verdict import VERDICTS
from pipeline.progress import Progress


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
