"""The compile cache (flight/codegen.py): one process compiles a library while the others wait on its lock, a
stale lock is taken over, a hung holder is outwaited, and an observer hears what compiles and for how long."""

from __future__ import annotations

import multiprocessing
import os
import socket
import stat
import time

import pytest

from flight import codegen

SOURCE = b"double fw_test_twice(double x) { return 2.0 * x; }\n"
real_compiler = codegen.c_compiler()
needs_compiler = pytest.mark.skipif(real_compiler is None, reason="no C compiler on this machine")


def _counting_compiler(folder, delay_s: float = 1.0):
    """A compiler that notes each run in ``folder/runs`` and takes ``delay_s`` longer than the real one."""
    script = folder / "cc-counting"
    script.write_text(f'#!/bin/sh\necho run >> "{folder / "runs"}"\nsleep {delay_s}\nexec "{real_compiler}" "$@"\n')
    script.chmod(script.stat().st_mode | stat.S_IEXEC)
    return str(script)


def _compile_in_a_process(cache: str, compiler: str, name: str, events) -> str:
    os.environ["FLIGHTWORTHY_CACHE"] = cache
    heard = []
    with codegen.observed(heard.append):
        path = codegen.compiled_library(name, SOURCE, compiler)
    events.put([event.kind for event in heard])
    return str(path)


@needs_compiler
def test_processes_compiling_one_library_at_once_compile_it_once(tmp_path):
    compiler = _counting_compiler(tmp_path)
    context = multiprocessing.get_context("spawn")
    events = context.Manager().Queue()
    with context.Pool(3) as pool:
        paths = pool.starmap(_compile_in_a_process, [(str(tmp_path / "cache"), compiler, "fw_test", events)] * 3)
    assert len(set(paths)) == 1 and os.path.exists(paths[0])
    assert (tmp_path / "runs").read_text().count("run") == 1
    kinds = sorted(events.get() for _ in range(3))
    assert kinds.count([codegen.COMPILING, codegen.COMPILED]) == 1  # the one that compiled
    assert all(k in ([codegen.WAITING, codegen.WAITED], [codegen.COMPILING, codegen.COMPILED], []) for k in kinds)
    assert not list((tmp_path / "cache").glob("*.lock"))  # released


def _lock_of(cache, name: str):
    key = codegen.hashlib.sha256(SOURCE + real_compiler.encode() + " ".join(codegen.COMPILE_FLAGS).encode())
    return cache / f"{name}_{key.hexdigest()[:24]}.so.lock"


@needs_compiler
def test_the_lock_of_a_process_that_is_gone_is_taken_over_at_once(tmp_path, monkeypatch):
    monkeypatch.setenv("FLIGHTWORTHY_CACHE", str(tmp_path))
    gone = multiprocessing.get_context("spawn").Process(target=time.sleep, args=(0,))
    gone.start()
    gone.join()
    lock = _lock_of(tmp_path, "fw_gone")
    lock.write_text(f"{gone.pid} {socket.gethostname()} {time.time()}\n")
    heard = []
    with codegen.observed(heard.append):
        start = time.monotonic()
        codegen.compiled_library("fw_gone", SOURCE, real_compiler)
    assert time.monotonic() - start < 30.0 and [e.kind for e in heard] == [codegen.COMPILING, codegen.COMPILED]
    assert heard[1].seconds > 0.0 and not lock.exists()


@needs_compiler
def test_an_old_lock_is_stale_and_a_live_holder_is_outwaited(tmp_path, monkeypatch):
    monkeypatch.setenv("FLIGHTWORTHY_CACHE", str(tmp_path))
    old = _lock_of(tmp_path, "fw_old")
    old.write_text(f"1 another-host {time.time() - 3600}\n")
    os.utime(old, (time.time() - 3600, time.time() - 3600))
    assert codegen._stale(old)  # older than any compile, whoever holds it
    live = _lock_of(tmp_path, "fw_live")
    live.write_text(f"{os.getpid()} {socket.gethostname()} {time.time()}\n")  # this process: alive, never releases
    assert not codegen._stale(live)
    monkeypatch.setattr(codegen, "STALE_LOCK_S", 0.6)
    heard = []
    with codegen.observed(heard.append):
        codegen.compiled_library("fw_live", SOURCE, real_compiler)
    assert [e.kind for e in heard] == [codegen.WAITING, codegen.WAITED, codegen.COMPILING, codegen.COMPILED]
    assert 0.6 <= heard[1].seconds < 5.0
    assert not live.exists()  # grown older than STALE_LOCK_S while waited on: taken over, then released


@needs_compiler
def test_a_lock_that_never_ages_is_outwaited_and_left_to_its_holder(tmp_path, monkeypatch):
    monkeypatch.setenv("FLIGHTWORTHY_CACHE", str(tmp_path))
    future = _lock_of(tmp_path, "fw_future")
    future.write_text(f"1 another-host {time.time()}\n")
    os.utime(future, (time.time() + 3600, time.time() + 3600))  # a clock ahead on a shared cache folder
    monkeypatch.setattr(codegen, "STALE_LOCK_S", 0.6)
    heard = []
    with codegen.observed(heard.append):
        library = codegen.compiled_library("fw_future", SOURCE, real_compiler)
    assert library.exists() and [e.kind for e in heard] == [codegen.WAITING, codegen.WAITED, codegen.COMPILING, codegen.COMPILED]
    assert future.exists()  # not ours


def test_without_a_compiler_an_observer_hears_it(monkeypatch):
    monkeypatch.setattr(codegen, "c_compiler", lambda: None)
    heard = []
    with codegen.observed(heard.append):
        assert codegen.c_library("fw_none", SOURCE, {}) is None
    assert heard == [codegen.CompileEvent(codegen.NO_COMPILER, "fw_none")]
    assert codegen.c_library("fw_none", SOURCE, {}) is None  # unobserved: silent
