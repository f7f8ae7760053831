"""Progress on stderr for every long command: a one-line bar redrawn with ``\\r`` on a terminal,
periodic lines otherwise.

No dependency: plain writes. The line carries items done / total, for batch jobs the count of every
verdict so far, and an ETA from the mean wall time of the items run in this session (resumed
jobs count as done, not in the ETA). The batch counts verdicts (:meth:`Progress.update`); the
reproduction calls it as ``progress(done, total)``.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


def format_duration(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    if seconds >= 3600:
        return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m"
    if seconds >= 60:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds}s"


class Progress:
    """Counts finished items, by category (a batch: its verdicts) when given, and shows them.

    ``categories`` are the names counted and shown, in that order (every one, zeros included);
    ``clock`` is injectable for tests.
    """

    def __init__(self, total: int, *, label: str = "batch", unit: str = "jobs", categories: tuple[str, ...] = (),
                 stream: TextIO | None = None, tty: bool | None = None, interval_s: float = 10.0, width: int = 24,
                 clock=time.monotonic):
        self.total = total
        self.label, self.unit = label, unit
        self.counts = dict.fromkeys(categories, 0)
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.interval_s = interval_s
        self.width = width
        self._clock = clock
        self._start = clock()
        self._last_line = -float("inf")
        self._last_text = ""
        self.done = 0
        self.skipped = 0

    def skip(self, verdict: str) -> None:
        """A job already complete (``--resume``)."""
        self.skipped += 1
        self._count(verdict)

    def update(self, verdict: str) -> None:
        """A job finished in this session."""
        self._count(verdict)
        self._show(final=False)

    def __call__(self, done: int, total: int) -> None:
        """The callback form (``progress(done, total)``): items counted by the caller."""
        self.total, self.done = total, done
        self._show(final=done >= total)

    def _count(self, category: str) -> None:
        self.done += 1
        self.counts[category] = self.counts.get(category, 0) + 1

    def eta_s(self) -> float | None:
        ran = self.done - self.skipped
        if ran == 0:
            return None
        return (self._clock() - self._start) / ran * (self.total - self.done)

    def line(self) -> str:
        eta = self.eta_s()
        eta_text = "--" if eta is None else format_duration(eta)
        elapsed = format_duration(self._clock() - self._start)
        counts = "".join(f"  {name} {count}" for name, count in self.counts.items())
        return f"{self.done}/{self.total} {self.unit}{counts}  elapsed {elapsed}  ETA {eta_text}"

    def bar(self) -> str:
        filled = self.width * self.done // self.total if self.total else self.width
        return "[" + "#" * filled + "." * (self.width - filled) + "] "

    def start(self) -> None:
        self._show(final=False, force=True)

    def finish(self, note: str = "") -> None:
        self._show(final=True, note=note)

    def _show(self, *, final: bool, force: bool = False, note: str = "") -> None:
        now = self._clock()
        text = self.line() + (f"  {note}" if note else "")
        if self.tty:
            self.stream.write("\r" + self.bar() + text + "\x1b[K" + ("\n" if final else ""))
        elif (final and text != self._last_text) or force or now - self._last_line >= self.interval_s:
            self.stream.write(f"{self.label}: {text}\n")
            self._last_line = now
            self._last_text = text
        self.stream.flush()
