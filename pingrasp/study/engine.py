"""Where the studies' solves run: this machine's process pool or a Dask cluster.

:func:`open_engine` returns an object with :class:`~pingrasp.study.pool.ProcessPool`'s
interface: ``run(work, tasks)`` yields ``(index, outcome)`` as the tasks finish, where
``outcome`` is ``work(tasks[index])`` or a :class:`~pingrasp.study.pool.Failure`.

Which engine (the first that applies):

- ``scheduler`` (or ``$PINGRASP_SCHEDULER``) is an address, ``tcp://host:8786``: the
  tasks go to that existing ``dask.distributed`` cluster through a ``Client``
  (:class:`DaskEngine`); ``jobs`` is not used (the cluster has its own workers).
- ``scheduler == "local"``: a ``LocalCluster`` of ``jobs`` worker processes with one
  thread each is started for the run and closed after it.
- otherwise :class:`~pingrasp.study.pool.ProcessPool` with ``jobs`` workers: measured
  faster than a ``LocalCluster`` for small runs on one machine (docs/cluster.md), so
  it stays the default of ``--jobs K``.

A Dask worker keeps its state between tasks as a pool worker does: ``work`` keeps a
solver in the worker process's module globals, and ``initializer(*initargs)`` runs
once per worker process and run, before its first task (:func:`run_task`).  Every
task is independent of where and in which order it runs, so the outcomes are the
same on every engine and worker count.

Failures on Dask: a task that raises gives a ``Failure`` with the exception and its
traceback; the others go on.  A worker process that dies takes its running task
with it; the scheduler reschedules that task on another worker and gives up after
``distributed.scheduler.allowed-failures`` deaths (Dask's default 3; the local
cluster started here uses :data:`ALLOWED_FAILURES`, like the pool's one retry
alone), which gives a ``Failure`` with ``died=True``.  A scheduler that does not
answer within :data:`CONNECT_TIMEOUT_S`, or has no worker by then, gives
:class:`~pingrasp.exceptions.EngineError`.
Ctrl-C, or the caller closing the generator, cancels the futures not finished and
closes the client (and the local cluster, whose workers ignore SIGINT as the pool's
do: :func:`workers_ignore_sigint`); on an external cluster a task already running
finishes on its worker, its outcome discarded.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import signal
import threading
import traceback
import uuid
from collections.abc import Callable, Iterator, Sequence

from ..exceptions import EngineError
from .pool import Failure, ProcessPool

#: the environment variable naming the scheduler when no ``scheduler`` is given
SCHEDULER_ENV = "PINGRASP_SCHEDULER"
#: the ``scheduler`` value that starts a LocalCluster of ``jobs`` workers for the run
LOCAL = "local"
#: how long to wait for a scheduler to answer [s]
CONNECT_TIMEOUT_S = 5
#: deaths of a worker running one task before the local cluster gives that task up
ALLOWED_FAILURES = 1
#: the variables that set a process's BLAS / OpenMP threads
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
_ADDRESS = re.compile(r"^(tcp|tls|ucx|inproc|ws|wss)://[^\s/]+$|^[\w.\-]+:\d+$")

_INITIALISED: set[str] = set()
_INIT_LOCK = threading.Lock()


def scheduler_address(scheduler: str | None = None) -> str | None:
    """The scheduler to use: ``scheduler``, else ``$PINGRASP_SCHEDULER``, else None (the
    process pool).  Raises :class:`EngineError` for a value that is no address."""
    value = scheduler if scheduler is not None else os.environ.get(SCHEDULER_ENV)
    value = (value or "").strip()
    if not value:
        return None
    if value != LOCAL and not _ADDRESS.match(value):
        source = "--scheduler" if scheduler is not None else f"${SCHEDULER_ENV}"
        raise EngineError(f"{source} {value!r}: not a scheduler address (e.g. "
                          f"tcp://host:8786, or {LOCAL!r} for a local cluster)")  # fmt: skip
    return value


def open_engine(
    jobs: int = 1,
    scheduler: str | None = None,
    *,
    initializer: Callable | None = None,
    initargs: tuple = (),
):
    """The engine of a run (see the module docstring): a :class:`DaskEngine` when a
    scheduler is named, else a :class:`~pingrasp.study.pool.ProcessPool` of ``jobs``."""
    address = scheduler_address(scheduler)
    if address is None:
        return ProcessPool(jobs, initializer=initializer, initargs=initargs)
    return DaskEngine(address, jobs, initializer=initializer, initargs=initargs)


def worker_environ() -> dict[str, str]:
    """The BLAS threads of this process, for the workers of a local Dask cluster.

    Dask's nanny sets :data:`THREAD_VARIABLES` to 1 in its workers by default.  The
    number of BLAS threads changed the last digits of some IPOPT solves (its summation
    order; measured: a tripod row with planes, J1 2.946150e-22 m^2 with two threads and
    2.946163e-22 with one) until IPOPT's own BLAS was set to one thread in every process
    (:mod:`pingrasp.nlp.threads`, 2026-12-22), whatever these variables say.  They still
    set the threads of NumPy's and SciPy's BLAS (the starts' least squares, the grasp
    analysis); the workers get this process's values (when unset: the CPU count,
    OpenBLAS's own default), so that every process of a run, Dask's workers and the
    pool's (which inherit this environment), computes with the same settings.
    """
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cpus = os.cpu_count() or 1
    return {k: os.environ.get(k, str(cpus)) for k in THREAD_VARIABLES}


def run_task(work: Callable, token: str, initializer: Callable | None, initargs: tuple, task):
    """On a Dask worker: the run's ``initializer`` once per process (``token`` names the
    run), then ``work(task)``."""
    if initializer is not None:
        with _INIT_LOCK:
            if token not in _INITIALISED:
                initializer(*initargs)
                _INITIALISED.add(token)
    return work(task)


class DaskEngine:
    """Runs tasks on a ``dask.distributed`` cluster: ``address`` (a scheduler's) or
    :data:`LOCAL` (a ``LocalCluster`` of ``jobs`` one-thread worker processes)."""

    def __init__(self, address: str, jobs: int = 1, *, initializer: Callable | None = None,
                 initargs: tuple = ()):  # fmt: skip
        if int(jobs) < 1:
            raise ValueError(f"jobs must be >= 1, got {jobs!r}")
        self.address = address
        self.jobs = int(jobs)
        self.initializer = initializer
        self.initargs = tuple(initargs)

    def connect(self):
        """``(client, cluster)``: a client of the scheduler (cluster None) or of a new local
        cluster; :class:`EngineError` when the scheduler does not answer in time or has no
        worker."""
        import dask
        from distributed import Client, LocalCluster

        if self.address != LOCAL:
            return self.remote_client(), None
        try:
            with (
                dask.config.set({
                    "distributed.scheduler.allowed-failures": ALLOWED_FAILURES,
                    "distributed.nanny.pre-spawn-environ": worker_environ(),
                }),
                workers_ignore_sigint(),
            ):  # fmt: skip
                cluster = LocalCluster(
                    n_workers=self.jobs, threads_per_worker=1, processes=True,
                    dashboard_address=None, silence_logs=logging.ERROR,
                )  # fmt: skip
        except (OSError, RuntimeError) as exc:  # e.g. a worker process that cannot start
            raise EngineError(f"could not start a local Dask cluster of {self.jobs} "
                              f"worker(s): {exc}") from None  # fmt: skip
        return Client(cluster, set_as_default=False), cluster

    def remote_client(self):
        """A client of the scheduler at ``address`` that has at least one worker."""
        from distributed import Client

        where, wait = f"scheduler {self.address}", f"within {CONNECT_TIMEOUT_S} s"
        try:
            client = Client(self.address, timeout=f"{CONNECT_TIMEOUT_S}s", set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise EngineError(f"{where}: no answer {wait} ({exc}); is it running, and "
                              "reachable from here?") from None  # fmt: skip
        try:
            client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError):
            client.close()
            raise EngineError(f"{where}: no worker joined {wait}; start some: dask worker "
                              f"{self.address} --nthreads 1 --nworkers K") from None  # fmt: skip
        return client

    def run(self, work: Callable, tasks: Sequence) -> Iterator[tuple[int, object]]:
        """Yield ``(i, outcome)`` for every task, in the order they finish (as
        :meth:`ProcessPool.run <pingrasp.study.pool.ProcessPool.run>`)."""
        from distributed import as_completed

        tasks = list(tasks)
        if not tasks:
            return
        client, cluster = self.connect()
        token = uuid.uuid4().hex
        futures: dict = {}
        try:
            for i, task in enumerate(tasks):
                try:
                    f = client.submit(run_task, work, token, self.initializer, self.initargs,
                                      task, key=f"pingrasp-{token}-{i}", pure=False)  # fmt: skip
                except Exception as exc:  # noqa: BLE001 - e.g. a task that does not pickle
                    yield i, Failure(f"{type(exc).__name__}: {exc}", traceback.format_exc())
                    continue
                futures[f.key] = (i, f)
            pending = [f for _, f in futures.values()]
            for f in as_completed(pending, loop=client.loop) if pending else ():
                i = futures.pop(f.key)[0]
                yield i, outcome_of(f)
        finally:  # also on Ctrl-C or when the caller closes the generator
            _close(client, cluster, [f for _, f in futures.values()])


@contextlib.contextmanager
def workers_ignore_sigint():
    """While the block starts worker processes: SIGINT ignored, which they inherit, so that
    a Ctrl-C (the terminal sends it to the whole process group) reaches this process alone,
    which then closes the cluster (as the pool's workers ignore it).  A Ctrl-C during the
    block (the cluster's start, about a second) is lost.  Only in the main thread
    (elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def outcome_of(future):
    """A finished future's result, or the :class:`Failure` that stands for it."""
    from distributed import KilledWorker

    if future.status == "finished":
        try:
            return future.result()
        except Exception as exc:  # noqa: BLE001 - e.g. a result that does not unpickle
            return Failure(f"{type(exc).__name__}: {exc}", traceback.format_exc())
    if future.status == "cancelled":
        return Failure("the cluster cancelled this task (its scheduler or client went away)")
    exc = future.exception()
    if isinstance(exc, KilledWorker):
        return Failure(f"its worker process died each time it ran it ({exc})", died=True)
    tb = "".join(traceback.format_exception(type(exc), exc, future.traceback()))
    return Failure(f"{type(exc).__name__}: {exc}", tb)


def _close(client, cluster, unfinished: list) -> None:
    """Cancel the futures not finished, close the client and the local cluster."""
    try:
        if unfinished:
            client.cancel(unfinished, force=True)
    except Exception:  # noqa: BLE001, S110 - the scheduler may be gone; closing goes on
        pass
    client.close()
    if cluster is not None:
        cluster.close()


__all__ = [
    "CONNECT_TIMEOUT_S",
    "LOCAL",
    "SCHEDULER_ENV",
    "DaskEngine",
    "open_engine",
    "outcome_of",
    "run_task",
    "scheduler_address",
    "worker_environ",
    "workers_ignore_sigint",
]
