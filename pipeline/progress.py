"""Progress on stderr for every long command: a one-line bar redrawn with ``\\r`` on a terminal,
periodic lines otherwise. The commands own it (library code takes a callback and stays silent).

No dependency: plain writes. The line carries items done / total, for batch jobs the count of every
verdict so far, the elapsed time, an ETA and the jobs in flight with their phase (``planning``,
``refining``, ``starting the flight``, ``flying 40 %``, ``reporting``, as the workers report them). It is redrawn at least every
``interval_s`` (1 s on a terminal, 10 s otherwise) by :meth:`Progress.tick`, which a caller calls
often (the batch: :class:`Ticker`, a thread), so the elapsed time moves while jobs run.

The ETA comes from per-job times: the mean wall time of the jobs finished in this session (from
their start to their end, not the batch's elapsed time), applied to the jobs still queued and to
what remains of the running ones, divided by the workers (:meth:`Progress.eta_s`). Resumed jobs
count as done, not in the ETA. Time a job spends in a compile phase (:func:`compile_phase`: the
first run on a machine compiles the NMPC's C code, once) is left out of its time: the jobs after it
do not compile. The reproduction calls it as ``progress(done, total)``; its ETA is
then elapsed / done x remaining. :class:`Silent` is the no-op observer (``--quiet``, library use).
"""

from __future__ import annotations

import shutil
import sys
import threading
import time
from collections.abc import Callable, Mapping
from typing import TextIO

TTY_INTERVAL_S = 1.0  # a terminal is redrawn at least this often (the promise: every 2 s)
LINE_INTERVAL_S = 10.0  # a log gets a line at least this often
_COMPILING = "compiling "
_WAITING = "waiting for another process compiling "
NO_COMPILER_NOTE = ("no C compiler found (cc, gcc or clang on PATH, or $CC): the NMPC runs its Python step "
                    "(the same numbers, slower)")


def compile_phase(what: str, *, waiting: bool = False) -> str:
    """The phase a job shows while ``what`` compiles (``"the NMPC for c172p"``), or while it waits for
    another process compiling it: "compiling the NMPC for c172p (once per machine)"."""
    return f"{_WAITING if waiting else _COMPILING}{what} (once per machine)"


def is_compile_phase(phase: str | None) -> bool:
    return bool(phase) and (phase.startswith(_COMPILING) or phase.startswith(_WAITING))


def format_duration(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    if seconds >= 3600:
        return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m"
    if seconds >= 60:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds}s"


class Silent:
    """The observer that shows nothing: the batch's default and ``--quiet``."""

    def skip(self, category: str) -> None: ...
    def start(self) -> None: ...
    def started(self, key: str) -> None: ...
    def update(self, category: str, key: str | None = None) -> None: ...
    def tick(self, phases: Mapping[str, str] | None = None) -> None: ...
    def note(self, text: str) -> None: ...
    def finish(self, note: str = "") -> None: ...
    def __call__(self, done: int, total: int) -> None: ...


class Progress(Silent):
    """Counts finished items, by category (a batch: its verdicts) when given, and shows them.

    ``categories`` are the names counted and shown, in that order (every one, zeros included);
    ``workers`` the items run at once (for the ETA); ``clock`` is injectable for tests. All methods
    may be called from several threads.
    """

    def __init__(self, total: int, *, label: str = "batch", unit: str = "jobs", categories: tuple[str, ...] = (),
                 workers: int = 1, stream: TextIO | None = None, tty: bool | None = None, interval_s: float | None = None,
                 width: int = 24, columns: int | None = None, clock=time.monotonic):
        self.total = total
        self.label, self.unit = label, unit
        self.counts = dict.fromkeys(categories, 0)
        self.workers = max(1, int(workers))
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.interval_s = interval_s if interval_s is not None else (TTY_INTERVAL_S if self.tty else LINE_INTERVAL_S)
        self.width = width
        self.columns = columns
        self._clock = clock
        self._lock = threading.RLock()
        self._start = clock()
        self._last_line = -float("inf")
        self._last_text = ""
        self._running: dict[str, float] = {}  # key -> when it started
        self._phases: dict[str, str] = {}
        self._compile_since: dict[str, float] = {}  # key -> when its current compile phase began
        self._compile_s: dict[str, float] = {}  # key -> time in compile phases before that
        self._job_s: list[float] = []
        self.done = 0
        self.skipped = 0

    # ---------------------------------------------------------------------------- events

    def skip(self, category: str) -> None:
        """An item already complete (``--resume``)."""
        with self._lock:
            self.skipped += 1
            self._count(category)

    def started(self, key: str) -> None:
        """An item is now running (shown with its phase until :meth:`update` names it)."""
        with self._lock:
            self._running[key] = self._clock()

    def update(self, category: str, key: str | None = None) -> None:
        """An item finished in this session (``key`` as given to :meth:`started`)."""
        with self._lock:
            began = self._running.pop(key, None) if key is not None else None
            self._phases.pop(key, None)
            if began is not None:
                self._job_s.append(self._clock() - began - self._compiled_s(key))
            self._compile_since.pop(key, None)
            self._compile_s.pop(key, None)
            self._count(category)
            self._show(final=False)

    def tick(self, phases: Mapping[str, str] | None = None) -> None:
        """Called often: records the running items' phases and redraws when the interval is up."""
        with self._lock:
            if phases is not None:
                self._phases = {k: v for k, v in phases.items() if k in self._running}
                self._time_compiles()
            self._show(final=False)

    def _time_compiles(self) -> None:
        """Start or stop each running item's compile clock as its phase enters or leaves a compile phase."""
        now = self._clock()
        for key in self._running:
            compiling = is_compile_phase(self._phases.get(key))
            if compiling and key not in self._compile_since:
                self._compile_since[key] = now
            elif not compiling and key in self._compile_since:
                self._compile_s[key] = self._compile_s.get(key, 0.0) + now - self._compile_since.pop(key)

    def _compiled_s(self, key: str) -> float:
        """The time ``key`` has spent in compile phases so far."""
        since = self._compile_since.get(key)
        return self._compile_s.get(key, 0.0) + (self._clock() - since if since is not None else 0.0)

    def note(self, text: str) -> None:
        """A message on its own line (e.g. a worker died), then the progress again."""
        with self._lock:
            if self.tty:
                self.stream.write("\r\x1b[K" + text + "\n")
            else:
                self.stream.write(f"{self.label}: {text}\n")
            self._show(final=False, force=True)

    def __call__(self, done: int, total: int) -> None:
        """The callback form (``progress(done, total)``): items counted by the caller."""
        with self._lock:
            self.total, self.done = total, done
            self._show(final=done >= total)

    def start(self) -> None:
        with self._lock:
            self._show(final=False, force=True)

    def finish(self, note: str = "") -> None:
        with self._lock:
            self._running.clear()
            self._phases.clear()
            self._compile_since.clear()
            self._compile_s.clear()
            self._show(final=True, note=note)

    def _count(self, category: str) -> None:
        self.done += 1
        self.counts[category] = self.counts.get(category, 0) + 1

    # ---------------------------------------------------------------------------- the line

    def eta_s(self) -> float | None:
        """Seconds left (see the module docstring); None before the first item of this session ends."""
        remaining = self.total - self.done
        if remaining <= 0:
            return 0.0
        if not self._job_s:
            ran = self.done - self.skipped
            if ran == 0 or self._running:
                return None
            return (self._clock() - self._start) / ran * remaining  # the callback form: no per-item times
        mean_s = sum(self._job_s) / len(self._job_s)
        now = self._clock()
        left_running = sum(max(mean_s - (now - began - self._compiled_s(key)), 0.0) for key, began in self._running.items())
        queued = max(remaining - len(self._running), 0)
        return (queued * mean_s + left_running) / min(self.workers, remaining)

    def line(self) -> str:
        eta = self.eta_s()
        eta_text = "--" if eta is None else format_duration(eta)
        elapsed = format_duration(self._clock() - self._start)
        counts = "".join(f"  {name} {count}" for name, count in self.counts.items())
        text = f"{self.done}/{self.total} {self.unit}{counts}  elapsed {elapsed}  ETA {eta_text}"
        if self._running:
            running = ", ".join(f"{key} {self._phases.get(key, 'starting')}" for key in self._running)
            text += f"  | {running}"
        return text

    def bar(self) -> str:
        filled = self.width * self.done // self.total if self.total else self.width
        return "[" + "#" * filled + "." * (self.width - filled) + "] "

    def _show(self, *, final: bool, force: bool = False, note: str = "") -> None:
        now = self._clock()
        due = final or force or now - self._last_line >= self.interval_s
        text = self.line() + (f"  {note}" if note else "")
        if self.tty:
            if due or text != self._last_text:
                columns = self.columns or shutil.get_terminal_size((100, 24)).columns
                shown = (self.bar() + text)[: max(columns - 1, 20)]  # one row: \r cannot redraw a wrapped line
                self.stream.write("\r" + shown + "\x1b[K" + ("\n" if final else ""))
                self._last_line, self._last_text = now, text
        elif (final and text != self._last_text) or (due and not final):
            self.stream.write(f"{self.label}: {text}\n")
            self._last_line, self._last_text = now, text
        self.stream.flush()


class Ticker:
    """Calls ``tick(phases())`` every ``period_s`` in a daemon thread until :meth:`stop`.

    ``wait`` is ``threading.Event.wait``-like (returns True when stopped); tests pass a fake one.
    """

    def __init__(self, tick: Callable[[Mapping[str, str]], None], phases: Callable[[], Mapping[str, str]], *,
                 period_s: float = 0.5, wait: Callable[[float], bool] | None = None) -> None:
        self._tick, self._phases, self.period_s = tick, phases, period_s
        self._stopped = threading.Event()
        self._wait = wait or self._stopped.wait
        self._thread: threading.Thread | None = None

    def run(self) -> None:
        """The loop (the thread's body; tests call it directly with a fake ``wait``)."""
        while not self._wait(self.period_s) and not self._stopped.is_set():
            try:
                self._tick(self._phases())
            except Exception:  # noqa: BLE001 (a display problem must never stop the batch)
                pass

    def start(self) -> Ticker:
        self._thread = threading.Thread(target=self.run, name="flightworthy-progress", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stopped.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
