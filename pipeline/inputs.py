"""Reading the files a user names: regular files only, bounded sizes, JSON within bounds.

Every reader of a user's file goes through here (docs/hardening.md, "Files read"):

* :func:`regular_file` / :func:`read_regular_bytes` -- a FIFO, a device or a socket is refused
  before it is read (reading a FIFO with no writer blocks forever); the file is opened with
  ``O_NONBLOCK`` and checked on the open descriptor (``fstat``), so it cannot be swapped for a FIFO
  between the check and the read; the size is bounded before a byte is read;
* :func:`read_json_file` -- UTF-8 JSON nested at most :data:`MAX_JSON_NESTING` deep, integers
  within 64 bits (a 400-digit integer overflowed to ``OverflowError`` where a float was expected);
* :func:`side_file_problem` -- the files a reader opens beside the one named (``.prj``, ``.aux.xml``,
  world files), which must not be FIFOs either.

Every failure is a :class:`pipeline.errors.ConfigError` naming the file (and the key). Imports only
:mod:`pipeline.errors`.
"""

from __future__ import annotations

import contextlib
import json
import os
import stat
from pathlib import Path

from pipeline.errors import ConfigError

MAX_JSON_BYTES = 256 * 2**20  # a path.json of 1000 samples and 10^6 history entries is ~30 MB
MAX_JSON_NESTING = 32  # path.json nests 3 levels, report.json 8
MAX_JSON_INT = 2**64  # seeds are 64-bit; no count in these files comes near


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _not_regular(mode: int, name: str, what: str) -> ConfigError:
    if stat.S_ISDIR(mode):
        return ConfigError(f"is a folder, expected {what}", file=name)
    return ConfigError(f"is {_kind(mode)}, expected {what} in a regular file (reading it could wait forever)", file=name)


def _open_error(error: OSError, name: str, what: str) -> ConfigError:
    if isinstance(error, FileNotFoundError):
        return ConfigError("file not found", file=name)
    if isinstance(error, NotADirectoryError):
        return ConfigError("file not found (a part of the path is a file, not a folder)", file=name)
    if isinstance(error, IsADirectoryError):
        return ConfigError(f"is a folder, expected {what}", file=name)
    return ConfigError(f"cannot read {what}: {error.strerror or error}", file=name)


def regular_file(path: str | os.PathLike, *, what: str = "a file") -> Path:
    """``path`` if it names a regular file (symlinks followed); else a ConfigError saying what it is."""
    name = str(path)
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError) as error:  # ValueError: a NUL byte in the name
        if isinstance(error, ValueError):
            raise ConfigError("not a file name (it holds a NUL byte)", file=name.replace("\x00", "\\0")) from None
        raise _open_error(error, name, what) from None
    if not stat.S_ISREG(mode):
        raise _not_regular(mode, name, what)
    return Path(path)


def read_regular_bytes(path: str | os.PathLike, *, max_bytes: int, what: str = "a file") -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` (see the module docstring)."""
    name = str(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except ValueError:
        raise ConfigError("not a file name (it holds a NUL byte)", file=name.replace("\x00", "\\0")) from None
    except OSError as error:
        raise _open_error(error, name, what) from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise _not_regular(info.st_mode, name, what)
        if info.st_size > max_bytes:
            raise ConfigError(f"the file has {info.st_size} bytes, more than {max_bytes} ({what} is smaller)", file=name)
        with os.fdopen(fd, "rb", closefd=True) as handle:
            fd = -1
            data = handle.read(max_bytes + 1)
    except OSError as error:
        raise ConfigError(f"cannot read {what}: {error.strerror or error}", file=name) from None
    except MemoryError:
        raise ConfigError(f"{what} is too large for this machine's memory", file=name) from None
    finally:
        if fd >= 0:
            with contextlib.suppress(OSError):
                os.close(fd)
    if len(data) > max_bytes:  # it grew while being read
        raise ConfigError(f"the file has more than {max_bytes} bytes", file=name)
    return data


def read_regular_head(path: str | os.PathLike, max_bytes: int) -> bytes:
    """The first ``max_bytes`` bytes of a regular file (ConfigError otherwise, as :func:`read_regular_bytes`)."""
    name = str(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except (OSError, ValueError) as error:
        raise (_open_error(error, name, "a file") if isinstance(error, OSError) else ConfigError("not a file name", file=name)) from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise _not_regular(mode, name, "a file")
        return os.read(fd, max_bytes)
    except OSError as error:
        raise ConfigError(f"cannot read the file: {error.strerror or error}", file=name) from None
    finally:
        os.close(fd)


def read_json_file(path: str | os.PathLike, *, what: str = "a JSON file", max_bytes: int = MAX_JSON_BYTES):
    """A JSON document from a regular UTF-8 file, nested at most :data:`MAX_JSON_NESTING` deep,
    every integer within +-:data:`MAX_JSON_INT`; ConfigError naming the file (and the key) otherwise."""
    name = str(path)
    data = read_regular_bytes(path, max_bytes=max_bytes, what=what)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError(f"not UTF-8 text (byte {error.start}: {data[error.start:error.start + 1]!r}); expected {what}",
                          file=name) from None
    try:
        document = json.loads(text)
    except RecursionError:
        raise ConfigError(f"not valid JSON: nested more than {MAX_JSON_NESTING} levels deep", file=name) from None
    except ValueError as error:  # JSONDecodeError, and int() of more than 4300 digits
        raise ConfigError(f"not valid JSON ({' '.join(str(error).split())[:200]})", file=name) from None
    except MemoryError:
        raise ConfigError(f"{what} is too large for this machine's memory", file=name) from None
    problem = document_bounds_problem(document)
    if problem is not None:
        key, message = problem
        raise ConfigError(f"{key + ': ' if key else ''}{message}", file=name, key=key or None)
    return document


def document_bounds_problem(document, *, max_nesting: int = MAX_JSON_NESTING) -> tuple[str, str] | None:
    """``(key, message)`` of the first value of a parsed JSON or TOML document beyond the bounds
    (nesting, integers beyond 64 bits: ``tomllib`` and ``json`` return any size), or None.

    Iterative (no recursion), so a deep document is measured, not a crash."""
    stack = [(document, "", 0)]
    while stack:
        value, key, depth = stack.pop()
        if isinstance(value, (dict, list)):
            if depth >= max_nesting:
                return key, f"nested more than {max_nesting} levels deep"
            items = value.items() if isinstance(value, dict) else enumerate(value)
            for child_key, child in items:
                child_name = f"{key}[{child_key}]" if isinstance(value, list) else (f"{key}.{child_key}" if key else str(child_key))
                stack.append((child, child_name, depth + 1))
        elif isinstance(value, int) and not isinstance(value, bool) and abs(value) > MAX_JSON_INT:
            digits = len(str(abs(value)))
            return key, f"an integer of {digits} digits, beyond the 64-bit range this file's numbers have"
    return None


def side_file_problem(path: str | os.PathLike) -> str | None:
    """A file beside ``path`` that a reader may open with it (``name.*``, ``stem.*``: a ``.prj``, an
    ``.aux.xml``, a world file) and that is not a regular file or folder; None when there is none."""
    path = Path(path)
    try:
        siblings = list(path.parent.iterdir())
    except OSError:
        return None
    stem = path.stem
    for sibling in siblings:
        if sibling.name == path.name or not (sibling.name.startswith(path.name + ".") or sibling.name.startswith(stem + ".")):
            continue
        try:
            mode = os.stat(sibling).st_mode
        except OSError:
            continue  # a dangling symlink is not read
        if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
            return f"the file beside it, {sibling.name}, is {_kind(mode)}; a reader would open it with the grid (and could wait forever)"
    return None
