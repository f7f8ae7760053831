"""The executor seam of a batch: any ``concurrent.futures.Executor``, plus a supervisor.

* ``serial``: :class:`SerialExecutor`, in-process; ``submit`` runs the call at once.
* ``process``: ``ProcessPoolExecutor`` with the ``spawn`` context (JSBSim and CasADi are not
  fork-safe) and one native thread per worker (``OMP_NUM_THREADS`` & co. set before the pool starts).
* ``dask``: ``distributed.Client(address or LocalCluster(n_workers, threads_per_worker=1))``'s
  executor; Dask is imported only here, with a clear error when the ``dask`` extra is missing.

:func:`run_supervised` runs one submission per job, at most ``window`` at a time, so that when a
worker process dies (segfault, out of memory, ``kill -9``) the jobs that were running are known.
``ProcessPoolExecutor`` then fails *all* pending futures with ``BrokenProcessPool``: the supervisor
rebuilds the pool, re-runs the suspects one at a time to find the culprit (a job that dies alone
is the one that kills its worker) and resubmits everything that had not finished; ``on_rerun``
tells the caller, so that the summary says a worker died.

No orphans: every pool worker runs :func:`watch_parent`, a daemon thread that ends the worker
when the process that started it is gone (its parent pid changes: the batch died, ``kill -9``
included), checking every :data:`PARENT_POLL_S` seconds. A local Dask cluster's worker processes
already end with the batch process (Dask watches their parent itself); both are tested with
``kill -9`` (docs/batch.md, "No orphans").
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

from pipeline import interrupt
from pipeline.errors import ConfigError

EXECUTOR_KINDS = ("serial", "process", "dask")
NATIVE_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")
PARENT_POLL_S = 0.5
ORPHAN_EXIT_CODE = 70  # a worker that outlived the batch ends itself with this status


class SerialExecutor(cf.Executor):
    """Runs each call in the calling process when it is submitted (the reference executor)."""

    def __init__(self) -> None:
        self._shutdown = False

    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        if self._shutdown:
            raise RuntimeError("cannot schedule new futures after shutdown")
        future: cf.Future = cf.Future()
        future.set_running_or_notify_cancel()
        try:
            result = fn(*args, **kwargs)
        except Exception as error:  # noqa: BLE001 (as concurrent.futures does; KeyboardInterrupt and SystemExit propagate)
            future.set_exception(error)
        else:
            future.set_result(result)
        return future

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._shutdown = True


def pin_native_threads() -> None:
    """One native thread per worker: workers are the unit of parallelism, not BLAS threads."""
    for name in NATIVE_THREAD_VARIABLES:
        os.environ[name] = "1"


def _parent_gone(parent_pid: int) -> bool:
    return os.getppid() != parent_pid


def watch_parent(parent_pid: int | None = None, *, poll_s: float = PARENT_POLL_S, wait=time.sleep, gone=_parent_gone,
                 exit_now=os._exit) -> threading.Thread:
    """Start the daemon thread that ends this process once ``parent_pid`` (default: the current
    parent) is no longer its parent; the functions are injectable for tests."""
    parent = os.getppid() if parent_pid is None else parent_pid

    def watch() -> None:
        while not gone(parent):
            wait(poll_s)
        exit_now(ORPHAN_EXIT_CODE)  # no clean-up: the process that would collect results is gone

    thread = threading.Thread(target=watch, name="flightworthy-parent-watch", daemon=True)
    thread.start()
    return thread


def _worker_initializer(parent_pid: int | None = None) -> None:
    """``parent_pid``: the pool's process, passed in: a worker still importing when the batch process
    is killed would otherwise read its new parent (init) here and watch that forever."""
    pin_native_threads()
    interrupt.ignore_in_worker()  # the batch process handles Ctrl-C: it stops its workers itself
    watch_parent(parent_pid)


class DaskExecutor(cf.Executor):
    """A Dask client's executor that also closes the client (and its local cluster) on shutdown.

    ``finishes_running_jobs``: on a cluster of its own the running jobs stop with the cluster; on a
    scheduler given by address nothing can stop a task that runs, so an interrupted batch waits for
    them (docs/batch.md, "Ctrl-C")."""

    def __init__(self, client, cluster=None) -> None:
        self.client = client
        self._cluster = cluster
        self._inner = client.get_executor(pure=False)
        self.finishes_running_jobs = cluster is None

    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        return self._inner.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        try:
            self._inner.shutdown(wait=wait and not cancel_futures)
        finally:
            self.client.close()
            if self._cluster is not None:
                self._cluster.close()


def make_executor(kind: str, workers: int, dask_address: str | None = None) -> cf.Executor:
    """An executor of ``kind`` (``serial``, ``process`` or ``dask``) with ``workers`` workers."""
    if kind not in EXECUTOR_KINDS:
        raise ConfigError(f"--executor must be one of {', '.join(EXECUTOR_KINDS)}, got {kind!r}", key="executor")
    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}", key="workers")
    if kind == "serial":
        return SerialExecutor()
    pin_native_threads()  # inherited by spawned workers and Dask nannies
    if kind == "process":
        import multiprocessing  # noqa: PLC0415

        return cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"), initializer=_worker_initializer,
                                      initargs=(os.getpid(),))
    return _make_dask_executor(workers, dask_address)


DASK_ADDRESS_EXAMPLE = "tcp://10.0.0.5:8786"


def check_dask_address(address: str) -> str:
    """``--dask-address`` parsed as Dask parses it (``scheme://host:port``, the scheme ``tcp`` by
    default), before any job; ConfigError naming the option. Connecting is tried when the batch starts."""
    try:
        from distributed.comm.addressing import parse_address, parse_host_port  # noqa: PLC0415
        from distributed.comm.registry import backends  # noqa: PLC0415
    except ImportError:
        raise ConfigError("--executor dask needs the dask extra: pip install 'flightworthy[dask]'", key="executor") from None
    try:
        scheme, location = parse_address(address)
        if scheme not in backends:
            raise ValueError(f"unknown scheme {scheme!r}, expected one of {', '.join(sorted(backends))}")
        if scheme in ("tcp", "tls", "ws", "wss"):
            host, _ = parse_host_port(location)
            if not host or any(c.isspace() for c in host):
                raise ValueError(f"no host name in {address!r}")
    except (ValueError, TypeError) as error:
        raise ConfigError(f"--dask-address: not a Dask scheduler address ({error}); expected e.g. {DASK_ADDRESS_EXAMPLE}",
                          key="dask-address") from None
    return address


def _make_dask_executor(workers: int, dask_address: str | None) -> DaskExecutor:
    try:
        import distributed  # noqa: PLC0415
    except ImportError:
        raise ConfigError("--executor dask needs the dask extra: pip install 'flightworthy[dask]'", key="executor") from None
    if dask_address is not None:
        try:
            client = distributed.Client(check_dask_address(dask_address), timeout="10s")
        except (OSError, TimeoutError, ValueError) as error:
            raise ConfigError(f"cannot connect to the Dask scheduler at {dask_address}: {error}", key="dask-address") from None
        client.run(_worker_initializer)
        return DaskExecutor(client)
    cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR)
    client = distributed.Client(cluster)
    client.run(interrupt.ignore_in_worker)  # the batch process handles Ctrl-C (the terminal sends it to the workers too)
    return DaskExecutor(client, cluster)


def default_workers() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


# --------------------------------------------------------------------------------- supervisor


@dataclass(frozen=True)
class WorkerDied:
    """The outcome of a job whose worker process died while running it."""

    message: str


def _is_worker_death(error: BaseException) -> bool:
    if isinstance(error, BrokenProcessPool):
        return True
    # Dask reports a job that killed its worker (allowed-failures times) as KilledWorker
    return type(error).__name__ in ("KilledWorker", "CommClosedError")


def run_supervised(
    items: Iterable,
    submit_job: Callable[[cf.Executor, object], cf.Future],
    make: Callable[[], cf.Executor],
    *,
    window: int,
    on_result: Callable[[object, object], None],
    on_death: Callable[[object, WorkerDied], None],
    on_failure: Callable[[object, BaseException], None],
    on_rerun: Callable[[list, str], None] | None = None,
    on_wait: Callable[[int], None] | None = None,
) -> None:
    """Run every item through executors from ``make``, at most ``window`` submissions in flight.

    ``submit_job(executor, item)`` submits one item. Each finished item calls exactly one of
    ``on_result(item, result)``, ``on_death(item, WorkerDied)`` (its worker died running it) or
    ``on_failure(item, error)`` (the call raised, which a job function should never do). When a
    worker dies with several items in flight, ``on_rerun(items, message)`` is called before they
    are re-run one at a time. On
    ``KeyboardInterrupt`` pending submissions are cancelled, running workers are stopped and the
    interrupt is re-raised: items not reported did not finish. An executor whose running jobs cannot
    be stopped (``finishes_running_jobs``: a Dask scheduler given by address) is waited for first,
    each item that finished reported (``on_wait(n)`` is told first); a second ``KeyboardInterrupt``
    stops the wait.
    """
    todo = deque(items)
    suspects: deque = deque()  # items in flight at a pool break: re-run alone to find the culprit
    executor = make()
    in_flight: dict[cf.Future, object] = {}
    try:
        while todo or suspects or in_flight:
            isolating = bool(suspects)
            limit = 1 if isolating else window
            source = suspects if isolating else todo
            while source and len(in_flight) < limit:
                item = source.popleft()
                in_flight[submit_job(executor, item)] = item
            done, _ = cf.wait(list(in_flight), return_when=cf.FIRST_COMPLETED)
            broken: list = []
            for future in done:
                item = in_flight.pop(future)
                error = future.exception()
                if error is None:
                    on_result(item, future.result())
                elif isinstance(error, BrokenProcessPool):
                    broken.append((item, error))
                elif _is_worker_death(error):
                    on_death(item, WorkerDied(f"worker process died: {type(error).__name__}: {error}"))
                else:
                    on_failure(item, error)
            if not broken:
                continue
            # The pool is broken: every other in-flight future fails too; collect them.
            for future, item in list(in_flight.items()):
                error = future.exception()  # resolves promptly once the pool is broken
                if error is None:
                    on_result(item, future.result())
                else:
                    broken.append((item, error))
            in_flight.clear()
            _discard(executor)
            executor = make()
            if len(broken) == 1 or isolating:
                for item, error in broken:
                    on_death(item, WorkerDied(f"worker process died: {error}"))
            else:
                suspects.extend(item for item, _ in broken)
                if on_rerun is not None:
                    on_rerun([item for item, _ in broken], f"a worker process died with {len(broken)} jobs in flight: {broken[0][1]}")
    except BaseException:
        try:
            if getattr(executor, "finishes_running_jobs", False) and in_flight:
                if on_wait is not None:
                    on_wait(len(in_flight))
                _let_finish(in_flight, on_result)
        finally:
            for future in in_flight:
                future.cancel()
            _discard(executor)
        raise
    executor.shutdown(wait=True)


def _let_finish(in_flight: dict, on_result) -> None:
    """Wait for the submissions in flight and report each that finished with a result (the others run
    again when the batch is resumed)."""
    cf.wait(list(in_flight))
    for future, item in list(in_flight.items()):
        if not future.cancelled() and future.exception() is None:
            on_result(item, future.result())
            del in_flight[future]


def _discard(executor: cf.Executor) -> None:
    """Shut an executor down without waiting; stop its worker processes, if it has any."""
    processes = []
    if isinstance(executor, cf.ProcessPoolExecutor):
        processes = list((executor._processes or {}).values())  # noqa: SLF001 (no public API to stop workers)
    try:
        executor.shutdown(wait=False, cancel_futures=True)
    except TypeError:  # executors without cancel_futures
        executor.shutdown(wait=False)
    for process in processes:
        if process.is_alive():
            try:
                os.kill(process.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
    for process in processes:
        process.join(timeout=5)
