"""The console of a command: stdout and stderr that a reader going away cannot break.

A command prints while it writes its files (``plan`` prints the fitness before ``path.json`` is
renamed into place). When the reader of a pipe has gone (``flightworthy plan ... | head -1``,
``| true``), the next write raises :class:`BrokenPipeError`; raised inside a command, it would end
the command before its files are renamed into place. :func:`guarded_console` wraps both streams
for the command's life: a write or flush that finds the pipe closed points the stream's file
descriptor at ``/dev/null`` (the recipe of the Python documentation, "Note on SIGPIPE"), drops what
it could not write, and the command goes on: its files are written and its exit code is the one it
would have had with the console there. docs/hardening.md, "Closed console".
"""

from __future__ import annotations

import contextlib
import errno
import os
import sys
from collections.abc import Iterator


def _is_closed_pipe(error: OSError) -> bool:
    return isinstance(error, BrokenPipeError) or error.errno in (errno.EPIPE, errno.ECONNRESET)


class _Guarded:
    """A text stream whose writes and flushes survive a closed pipe (see the module docstring)."""

    def __init__(self, stream) -> None:
        self._stream = stream
        self.reader_gone = False

    def _silence(self) -> None:
        """Point the stream's descriptor at /dev/null: later writes (and the buffer) go nowhere."""
        self.reader_gone = True
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            try:
                os.dup2(devnull, self._stream.fileno())
            finally:
                os.close(devnull)
        except (OSError, ValueError, AttributeError):  # no descriptor (an in-memory stream): nothing to point
            pass

    def write(self, text: str) -> int:
        if self.reader_gone:
            return len(text)
        try:
            return self._stream.write(text)
        except OSError as error:
            if not _is_closed_pipe(error):
                raise
            self._silence()
            return len(text)

    def flush(self) -> None:
        if self.reader_gone:
            with contextlib.suppress(OSError, ValueError):
                self._stream.flush()  # the buffered rest, now into /dev/null
            return
        try:
            self._stream.flush()
        except OSError as error:
            if not _is_closed_pipe(error):
                raise
            self._silence()
            with contextlib.suppress(OSError, ValueError):
                self._stream.flush()

    def __getattr__(self, name: str):  # isatty, fileno, encoding, buffer, ...: the stream's own
        return getattr(self._stream, name)


@contextlib.contextmanager
def guarded_console() -> Iterator[None]:
    """``sys.stdout`` and ``sys.stderr`` guarded for the block; flushed (into /dev/null if their
    reader is gone) before they are put back, so that the interpreter's final flush is quiet too."""
    saved = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = _Guarded(saved[0]), _Guarded(saved[1])
    try:
        yield
    finally:
        guarded = sys.stdout, sys.stderr
        for stream in guarded:
            if isinstance(stream, _Guarded):
                with contextlib.suppress(OSError, ValueError):
                    stream.flush()
        sys.stdout, sys.stderr = saved
