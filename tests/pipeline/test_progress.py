"""The progress display (pipeline/progress.py): a bar on a terminal, a line now and then otherwise."""

from __future__ import annotations

import io

from pipeline.progress import Progress


def test_progress_bar_on_a_terminal_and_lines_otherwise():
    now = [0.0]
    terminal = io.StringIO()
    bar = Progress(4, stream=terminal, tty=True, clock=lambda: now[0])
    bar.start()
    bar.skip("FLYABLE")
    now[0] = 10.0
    bar.update("ERROR")
    text = terminal.getvalue()
    assert "\r[############............] 2/4 jobs  flyable 1  errors 1" in text and "ETA 20s" in text
    assert "\n" not in text
    bar.finish()
    assert terminal.getvalue().endswith("\n")

    log = io.StringIO()
    lines = Progress(3, stream=log, tty=False, interval_s=5.0, clock=lambda: now[0])
    lines.start()
    for step in (1.0, 2.0, 7.0):
        now[0] = 10.0 + step
        lines.update("FLYABLE")
    lines.finish()
    rows = log.getvalue().splitlines()
    assert "\r" not in log.getvalue()
    assert rows[0].startswith("batch: 0/3 jobs") and rows[-1].startswith("batch: 3/3 jobs  flyable 3  errors 0")
    assert len(rows) == 2  # start, the update past the 5 s interval; the final line would repeat it
