"""A CasADi function compiled to a shared library with the system C compiler, cached; else the function itself.

CasADi generates C code for the function (``Function.generate``); the compiler named by ``CC``
(else ``cc``, ``gcc`` or ``clang`` on ``PATH``) builds it (``-O2`` up to :data:`MAX_O2_INSTRUCTIONS`,
else ``-O1``; never fused multiply-adds, so that compiled and uncompiled agree) into a cache folder
(``$FLIGHTWORTHY_CACHE``, else ``$XDG_CACHE_HOME/flightworthy``, else ``~/.cache/flightworthy``),
named by the SHA-256 of the source and the compiler, so each function is compiled once per machine
and parallel processes never see a half-written library (written under a temporary name, then
renamed). No compiler, a failing compiler, an unwritable cache or a function of more than
:data:`MAX_COMPILED_INSTRUCTIONS`: the uncompiled function, which computes the same numbers. Silent, like every library module.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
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
    if compiler is None or function.n_instructions() > MAX_COMPILED_INSTRUCTIONS:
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
    with tempfile.TemporaryDirectory(dir=folder) as work:
        path = Path(work) / f"{name}.c"
        path.write_bytes(source)
        partial = Path(work) / library.name
        subprocess.run([compiler, *flags, str(path), "-o", str(partial), "-lm"], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=COMPILE_TIMEOUT_S)
        os.replace(partial, library)  # parallel processes never see a half-written library
    return library


def c_library(name: str, source: bytes, signatures: dict, *, flags: tuple[str, ...] = COMPILE_FLAGS) -> ctypes.CDLL | None:
    """Hand-written C ``source`` built by :func:`compiled_library` and loaded with :mod:`ctypes`, each
    function of ``signatures`` (``name: (argtypes, restype)``) declared; None without a working compiler."""
    compiler = c_compiler()
    if compiler is None:
        return None
    try:
        lib = ctypes.CDLL(str(compiled_library(name, source, compiler, flags=flags)))
    except (OSError, subprocess.SubprocessError):
        return None
    for function, (argtypes, restype) in signatures.items():
        getattr(lib, function).argtypes = argtypes
        getattr(lib, function).restype = restype
    return lib
