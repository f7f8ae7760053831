"""A CasADi function compiled to a shared library with the system C compiler, cached; else the function itself.

CasADi generates C code for the function (``Function.generate``); the compiler named by ``CC``
(else ``cc``, ``gcc`` or ``clang`` on ``PATH``) builds it (``-O2`` up to :data:`MAX_O2_INSTRUCTIONS`,
else ``-O1``; never fused multiply-adds, so that compiled and uncompiled agree) into a cache folder
(``$FLIGHTWORTHY_CACHE``, else ``$XDG_CACHE_HOME/flightworthy``, else ``~/.cache/flightworthy``),
named by the SHA-256 of the source and the compiler, so each function is compiled once per machine
and parallel processes never see a half-written library (written under a temporary name, then
renamed). One process compiles a library at a time: the others wait on a lock file beside it
(``<library>.lock``: pid, host, time; a lock whose process is gone on this host, or older than
:data:`STALE_LOCK_S`, is stale and taken over; after waiting that long a process compiles anyway,
the atomic rename keeping the result whole). No compiler, a failing compiler, an unwritable cache
or a function of more than :data:`MAX_COMPILED_INSTRUCTIONS`: the uncompiled function, which
computes the same numbers.

Silent, like every library module: a caller that wants to show a compile (it takes up to a minute
on a cold cache) observes it with :func:`observed`, which hands it :class:`CompileEvent`s.
"""

from __future__ import annotations

import contextlib
import contextvars
import ctypes
import hashlib
import os
import shutil
import socket
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

# No fused multiply-adds anywhere: each product rounded before its sum, as numpy and Python round it
# (the hand-written C of flight.nearest and flight.rti_step gives their Python code's numbers bit for bit).
COMPILE_FLAGS = ("-O1", "-fPIC", "-shared", "-ffp-contract=off")  # -O1: fast to compile, for functions too large for -O2
# -O2 halves the default 15-step RTI QP data's evaluation (31 -> 17 us, same bits) for about 10 % more
# compile time at its size (36 k instructions, about 17 s); beyond 40 k gcc's -O2 time grows to 3-5
# times -O1's (20 steps, 48 k: 31 against 8 s; 25 steps, 59 k: 43 against 9 s; measured 2026-12-17).
MAX_O2_INSTRUCTIONS = 40_000
O2_FLAGS = ("-O2", "-fPIC", "-shared", "-ffp-contract=off")
COMPILE_TIMEOUT_S = 600.0
# Larger functions stay uncompiled: gcc's time grows faster than the function (measured 2026-12-17
# without move blocking: the 15-step RTI QP data, 46 k instructions, 15 s of CPU at -O1; the 30-step
# one, 113 k, over 2.5 minutes).
MAX_COMPILED_INSTRUCTIONS = 60_000
STALE_LOCK_S = COMPILE_TIMEOUT_S + 60.0  # no compile holds its lock longer: the holder hangs or is gone
LOCK_POLL_S = 0.2

# What :func:`observed` callers hear (CompileEvent.kind).
COMPILING = "compiling"  # this process starts compiling ``name``
COMPILED = "compiled"  # ... and is done after ``seconds``
WAITING = "waiting"  # another process holds the lock of ``name``: this one waits for its library
WAITED = "waited"  # ... and waited ``seconds``
NO_COMPILER = "no_compiler"  # no C compiler: ``name`` runs uncompiled (the same numbers, slower)


@dataclass(frozen=True)
class CompileEvent:
    """A compile's progress, for an observer: :data:`COMPILING`, :data:`COMPILED`, :data:`WAITING`,
    :data:`WAITED` or :data:`NO_COMPILER`, the library or function ``name`` and the ``seconds`` it took."""

    kind: str
    name: str
    seconds: float = 0.0


_OBSERVER: contextvars.ContextVar[Callable[[CompileEvent], None] | None] = contextvars.ContextVar(
    "flightworthy_compile_observer", default=None)


@contextlib.contextmanager
def observed(observer: Callable[[CompileEvent], None]) -> Iterator[None]:
    """Within the ``with`` block (this thread or task), ``observer`` hears every :class:`CompileEvent`."""
    token = _OBSERVER.set(observer)
    try:
        yield
    finally:
        _OBSERVER.reset(token)


def _tell(kind: str, name: str, seconds: float = 0.0) -> None:
    observer = _OBSERVER.get()
    if observer is not None:
        observer(CompileEvent(kind, name, seconds))


def c_compiler() -> str | None:
    """The C compiler to use: ``$CC`` if it resolves, else the first of cc, gcc, clang on ``PATH``."""
    names = [os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"]
    for name in names:
        found = shutil.which(name)
        if found:
            return found
    return None


def cache_dir() -> Path:
    if os.environ.get("FLIGHTWORTHY_CACHE"):
        return Path(os.environ["FLIGHTWORTHY_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "flightworthy"


def compiled_function(function):
    """``(compiled, True)``, or ``(function, False)`` when it cannot be (or is too large to be) compiled here
    (``function``: a :class:`casadi.Function`; CasADi is imported here, so that the compiler and cache
    helpers of this module cost no CasADi import)."""
    import casadi as ca  # noqa: PLC0415

    compiler = c_compiler()
    if compiler is None:
        _tell(NO_COMPILER, function.name())
        return function, False
    if function.n_instructions() > MAX_COMPILED_INSTRUCTIONS:
        return function, False
    try:
        library = _library(function, compiler)
        return ca.external(function.name(), str(library)), True
    except (OSError, RuntimeError, subprocess.SubprocessError):
        return function, False


def _library(function, compiler: str) -> Path:
    import casadi as ca  # noqa: PLC0415

    with tempfile.TemporaryDirectory() as work:
        source = Path(work) / f"{function.name()}.c"
        generator = ca.CodeGenerator(source.name, {"with_header": False})
        generator.add(function)
        generator.generate(str(Path(work)) + os.sep)
        flags = O2_FLAGS if function.n_instructions() <= MAX_O2_INSTRUCTIONS else COMPILE_FLAGS
        return compiled_library(function.name(), source.read_bytes(), compiler, flags=flags, salt=ca.__version__)


def compiled_library(name: str, source: bytes, compiler: str, *, flags: tuple[str, ...] = COMPILE_FLAGS,
                     salt: str = "") -> Path:
    """The shared library built from C ``source`` with ``compiler`` and ``flags``, in the cache folder,
    named by the SHA-256 of all of them (built once per machine; raises OSError or
    :class:`subprocess.SubprocessError` when it cannot be built)."""
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    key = hashlib.sha256(source + compiler.encode() + " ".join(flags).encode() + salt.encode())
    library = folder / f"{name}_{key.hexdigest()[:24]}.so"
    if library.exists():
        return library
    with _compile_lock(library.with_name(library.name + ".lock"), name):
        if library.exists():  # another process built it while this one waited
            return library
        _tell(COMPILING, name)
        start = time.monotonic()
        with tempfile.TemporaryDirectory(dir=folder) as work:
            path = Path(work) / f"{name}.c"
            path.write_bytes(source)
            partial = Path(work) / library.name
            subprocess.run([compiler, *flags, str(path), "-o", str(partial), "-lm"], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=COMPILE_TIMEOUT_S)
            os.replace(partial, library)  # parallel processes never see a half-written library
        _tell(COMPILED, name, time.monotonic() - start)
    return library


@contextlib.contextmanager
def _compile_lock(lock: Path, name: str) -> Iterator[None]:
    """Hold ``lock`` (created exclusively, holding ``pid host time``) for the block: waits while another
    live process holds it, takes over a stale one (:func:`_stale`), and after :data:`STALE_LOCK_S` of
    waiting goes ahead without it."""
    waited_since = None
    held = False
    while True:
        try:
            descriptor = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            if _stale(lock):
                with contextlib.suppress(FileNotFoundError):
                    lock.unlink()
                continue
            now = time.monotonic()
            if waited_since is None:
                waited_since = now
                _tell(WAITING, name)
            if now - waited_since > STALE_LOCK_S:
                break  # the holder is hung: compile anyway (the rename keeps the library whole)
            time.sleep(LOCK_POLL_S)
            continue
        with os.fdopen(descriptor, "w") as record:
            record.write(f"{os.getpid()} {socket.gethostname()} {time.time():.3f}\n")
        held = True
        break
    if waited_since is not None:
        _tell(WAITED, name, time.monotonic() - waited_since)
    try:
        yield
    finally:
        if held:
            with contextlib.suppress(FileNotFoundError):
                lock.unlink()


def _stale(lock: Path) -> bool:
    """Whether ``lock`` was left by a process that is gone (this host), is older than :data:`STALE_LOCK_S`,
    or is unreadable and older than a few seconds (its writer died between creating and writing it)."""
    try:
        age_s = time.time() - lock.stat().st_mtime
        fields = lock.read_text(encoding="utf-8").split()
    except FileNotFoundError:
        return False  # released meanwhile: the next try creates it
    except (OSError, UnicodeDecodeError):
        fields = []
    if age_s > STALE_LOCK_S:
        return True
    if len(fields) < 2 or not fields[0].isdigit():
        return age_s > 5.0
    return fields[1] == socket.gethostname() and not _alive(int(fields[0]))


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host (POSIX signal 0; elsewhere assumed alive: the age decides)."""
    if os.name != "posix":
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's process
    return True


def c_library(name: str, source: bytes, signatures: dict, *, flags: tuple[str, ...] = COMPILE_FLAGS) -> ctypes.CDLL | None:
    """Hand-written C ``source`` built by :func:`compiled_library` and loaded with :mod:`ctypes`, each
    function of ``signatures`` (``name: (argtypes, restype)``) declared; None without a working compiler."""
    compiler = c_compiler()
    if compiler is None:
        _tell(NO_COMPILER, name)
        return None
    try:
        lib = ctypes.CDLL(str(compiled_library(name, source, compiler, flags=flags)))
    except (OSError, subprocess.SubprocessError):
        return None
    for function, (argtypes, restype) in signatures.items():
        getattr(lib, function).argtypes = argtypes
        getattr(lib, function).restype = restype
    return lib
