"""Ctrl-C that always stops (docs/batch.md, "Ctrl-C"): a SIGINT handler that remembers it was asked.

Python's own handler raises :class:`KeyboardInterrupt` where the main thread happens to be; code
that catches it there loses the request. CasADi does: a SIGINT during an IPOPT solve (the NLP
refinement) becomes the solver status ``NonIpopt_Exception_Thrown`` and the solve returns, so a
batch went on with an unrefined path (exit 0 after all 36 jobs), or the interrupt surfaced as
another exception and a job ``ERROR`` (exit 3). The handler installed by :func:`handling` still
raises :class:`KeyboardInterrupt` at once (numpy and plain Python stop there), and also records the
request; :func:`check` raises it again at the points where a swallowed interrupt resurfaces (after
a planner's run and its refinement, at every control step of a flight, when a batch job ends), and
:func:`requested` lets the CLI and the batch treat any exception raised after a Ctrl-C as the
interrupt, never as an error. Imports nothing of the project.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

_REQUESTED = threading.Event()
_DEPTH = [0]


def requested() -> bool:
    """Whether a SIGINT arrived since the outermost :func:`handling` block began."""
    return _REQUESTED.is_set()


def check() -> None:
    """Raise :class:`KeyboardInterrupt` if a SIGINT arrived (also one that some library swallowed)."""
    if _REQUESTED.is_set():
        raise KeyboardInterrupt


def _on_sigint(signum, frame) -> None:
    _REQUESTED.set()
    raise KeyboardInterrupt


@contextlib.contextmanager
def handling() -> Iterator[None]:
    """Install the recording SIGINT handler for the block (nested blocks share the outermost one).

    Outside the main thread (where no handler can be installed) the block only clears nothing and
    :func:`check` still sees a request recorded by the main thread's handler."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _DEPTH[0]:
        _DEPTH[0] += 1
        try:
            yield
        finally:
            _DEPTH[0] -= 1
        return
    _REQUESTED.clear()
    previous = signal.signal(signal.SIGINT, _on_sigint)
    _DEPTH[0] = 1
    try:
        yield
    finally:
        _DEPTH[0] = 0
        signal.signal(signal.SIGINT, previous)
        _REQUESTED.clear()


def ignore_in_worker() -> None:
    """In a batch's worker process: SIGINT (a terminal's Ctrl-C reaches the whole process group) is
    the batch process's to handle; it stops the workers itself."""
    with contextlib.suppress(ValueError):  # not the main thread: nothing to change
        signal.signal(signal.SIGINT, signal.SIG_IGN)
