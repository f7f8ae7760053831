"""One batch per output folder: an advisory lock, ``OUT/.lock``, held for the batch's life.

Two batches on one folder used to run side by side: each cleared the other's staging folders and
both exited 0 with job folders missing files (docs/batch.md, "One batch per folder"). The lock is
``flock`` on ``OUT/.lock`` (exclusive, never waited for), so the kernel releases it however its
holder ends (``kill -9`` included); the file says who holds it (pid, host, start time, command)
for the message of the batch that is refused. A file naming a holder whose lock is free is
*stale* (the holder died): the new batch takes it over and says so. The file is never removed
(removing it would let a third batch lock a new file while a second still holds the old one):
releasing empties it.

On a file system without ``flock`` (some network mounts) the file's holder is checked instead:
a holder on this host whose pid is alive, or on another host, refuses the folder.

:func:`batch_lock` is re-entrant within a process (the command holds it around the batch and its
exports, :func:`pipeline.batch.runner.run_batch` holds it too). Imports only the foundation.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import json
import os
import socket
import sys
from collections.abc import Iterator
from pathlib import Path

from pipeline.errors import ConfigError

LOCK_NAME = ".lock"

_HELD: dict[str, list] = {}  # resolved folder -> [descriptor, depth]


class FolderInUse(ConfigError):
    """Another batch holds the output folder's lock (exit 2)."""


def _holder_text(info: dict) -> str:
    if not info:
        return "another batch (starting: it has not written its name yet)"
    since = f" since {info['started_utc']}" if info.get("started_utc") else ""
    return f"batch pid {info.get('pid', '?')} on host {info.get('host', '?')}{since}"


def read_holder(folder: str | os.PathLike) -> dict:
    """What ``folder``'s lock file says of its holder (empty when free, unreadable or not a batch's)."""
    path = Path(folder) / LOCK_NAME
    try:
        if not path.is_file():
            return {}
        info = json.loads(path.read_text(encoding="utf-8") or "{}")
    except (OSError, ValueError):
        return {}
    return info if isinstance(info, dict) else {}


def _pid_alive(pid) -> bool:
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


def _record(fd: int) -> None:
    info = {"pid": os.getpid(), "host": socket.gethostname(),
            "started_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "command": " ".join(sys.argv)[:500]}
    os.ftruncate(fd, 0)
    os.pwrite(fd, (json.dumps(info) + "\n").encode("utf-8"), 0)
    os.fsync(fd)


def _refuse(folder: Path, info: dict) -> FolderInUse:
    return FolderInUse(f"the output folder is in use by {_holder_text(info)}; one batch per folder "
                       f"(wait for it, or give another --out; its lock: {folder / LOCK_NAME})", file=str(folder), key="out")


def _acquire(folder: Path) -> tuple[int, str | None]:
    """The lock's descriptor, held; and a note when a stale lock was taken over. FolderInUse if held."""
    path = folder / LOCK_NAME
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
    except OSError as error:
        raise ConfigError(f"cannot create the batch lock {path} ({error.strerror or error})", file=str(folder), key="out") from None
    earlier = read_holder(folder)
    try:
        import fcntl  # noqa: PLC0415 (POSIX only)

        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except (BlockingIOError, PermissionError):
        os.close(fd)
        raise _refuse(folder, read_holder(folder)) from None
    except (ImportError, OSError) as error:
        if isinstance(error, OSError) and error.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
            os.close(fd)
            raise ConfigError(f"cannot lock {path} ({error.strerror or error})", file=str(folder), key="out") from None
        # no flock here: the file's holder decides
        same_host = earlier.get("host") == socket.gethostname()
        if earlier and (not same_host or (_pid_alive(earlier.get("pid")) and earlier.get("pid") != os.getpid())):
            os.close(fd)
            raise _refuse(folder, earlier) from None
    note = None
    if earlier and earlier.get("pid") != os.getpid():
        note = f"took over the stale lock of {_holder_text(earlier)}: it is no longer running"
    _record(fd)
    return fd, note


@contextlib.contextmanager
def batch_lock(folder: str | os.PathLike, on_note=None) -> Iterator[None]:
    """Hold ``folder``'s batch lock for the block (made if missing); :class:`FolderInUse` if another
    batch holds it. ``on_note(text)`` hears that a stale lock was taken over."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ConfigError(f"cannot create the folder ({error.strerror or error})", file=str(folder), key="out") from None
    key = os.path.realpath(folder)
    if key in _HELD:
        _HELD[key][1] += 1
        try:
            yield
        finally:
            _HELD[key][1] -= 1
        return
    fd, note = _acquire(folder)
    if note and on_note is not None:
        on_note(note)
    _HELD[key] = [fd, 1]
    try:
        yield
    finally:
        del _HELD[key]
        with contextlib.suppress(OSError):
            os.ftruncate(fd, 0)  # free: no holder named (the file stays, see the module docstring)
        os.close(fd)  # releases the flock
