"""Worker processes for the studies (the sweep, derive), with crash isolation.

:class:`ProcessPool` runs ``work(task)`` for every task in ``spawn`` worker processes
(``concurrent.futures.ProcessPoolExecutor``) and yields each outcome as it comes.  A
worker may keep state for its lifetime (a solver with its NLP cache): ``work`` or
``initializer`` set it up in the worker's module globals, once per process.

Crash isolation: a worker that dies (e.g. a crash in native code) breaks the pool.
The tasks that were running then (each marks itself in a temporary folder while it
runs) are retried alone, each in a fresh process; the tasks that had not started are
run again in a new pool.  A task that kills its process when it runs alone gives a
:class:`Failure` with ``died=True``, and the others go on.  An exception that reaches
the pool (``work`` should catch its own) gives a :class:`Failure` too.

The workers live no longer than their parent: each asks the kernel to kill it when its
parent dies (``prctl(PR_SET_PDEATHSIG)`` on Linux) and watches its parent's pid from a
thread (everywhere), so a parent killed with ``kill -9`` leaves no worker (and hence no
multiprocessing resource tracker, which ends when its last user does).  Workers ignore
SIGINT: on Ctrl-C (which a terminal sends to the whole process group) the parent alone
gets ``KeyboardInterrupt``; it cancels the tasks not started, kills the workers and
re-raises, within a second, keeping the outcomes already yielded.  The same happens
when the caller stops iterating (the generator is closed).
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import multiprocessing as mp
import os
import re
import shutil
import signal
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

from ..result import process_alive

#: how often a worker checks that its parent is alive [s]
WATCH_PERIOD = 0.5
_POOL_DIR = re.compile(r"^pingrasp-pool-(\d+)-")


@dataclass(frozen=True)
class Failure:
    """A task without an outcome: ``error`` (the message), ``traceback`` (when it raised),
    ``died`` (True: its process died while it ran alone)."""

    error: str
    traceback: str | None = None
    died: bool = False


def _run_marked(work: Callable, markers: str, index: int, task):
    """In a worker: ``work(task)``, with a marker file that says the task is running."""
    marker = Path(markers) / f"{index}.running"
    marker.write_text(str(os.getpid()))
    try:
        return work(task)
    finally:
        marker.unlink(missing_ok=True)


def _set_parent_death_signal() -> bool:
    """Linux: the kernel sends this process SIGKILL when its parent dies; whether it could."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        return libc.prctl(1, int(signal.SIGKILL), 0, 0, 0) == 0  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - no libc or no prctl
        return False


def _end_now() -> None:
    """End this process at once (no clean-up: its parent is gone, nobody waits for it)."""
    os.kill(os.getpid(), getattr(signal, "SIGKILL", signal.SIGTERM))


def _watch_parent(parent: int) -> None:
    """In a daemon thread: end this process as soon as its parent is no longer ``parent``."""
    while os.getppid() == parent:
        time.sleep(WATCH_PERIOD)
    _end_now()


def die_with_parent(parent: int) -> None:
    """Make this process (a worker) end when ``parent`` (the pid of the process that
    started it) dies: see the module docstring."""
    _set_parent_death_signal()
    if os.getppid() != parent:  # it died before the signal was set
        _end_now()
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="pingrasp-parent-watch").start()  # fmt: skip


def _worker_start(parent: int, initializer: Callable | None, initargs: tuple) -> None:
    """A worker's first act: die with its parent, leave SIGINT to it, then the initializer."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent)
    if initializer is not None:
        initializer(*initargs)


def remove_dead_pool_folders() -> None:
    """Remove this user's marker folders of pools whose process is dead (a killed parent
    cannot remove its own)."""
    for d in Path(tempfile.gettempdir()).glob("pingrasp-pool-*"):
        m = _POOL_DIR.match(d.name)
        try:
            mine = d.is_dir() and d.stat().st_uid == os.getuid()
        except (OSError, AttributeError):  # AttributeError: no getuid (Windows)
            continue
        if m and mine and not process_alive(int(m[1])):
            shutil.rmtree(d, ignore_errors=True)


class ProcessPool:
    """``jobs`` spawn worker processes (see the module docstring)."""

    def __init__(self, jobs: int, *, initializer: Callable | None = None, initargs: tuple = ()):
        if int(jobs) < 1:
            raise ValueError(f"jobs must be >= 1, got {jobs!r}")
        self.jobs = int(jobs)
        self.initializer = initializer
        self.initargs = tuple(initargs)

    def run(self, work: Callable, tasks: Sequence) -> Iterator[tuple[int, object]]:
        """Yield ``(i, outcome)`` for every task, in the order they finish.

        ``outcome`` is ``work(tasks[i])`` or a :class:`Failure`.  ``work`` and the tasks
        must pickle (``work`` a module-level function).
        """
        tasks = list(tasks)
        pending = list(range(len(tasks)))
        isolated: list[int] = []
        remove_dead_pool_folders()
        with tempfile.TemporaryDirectory(prefix=f"pingrasp-pool-{os.getpid()}-") as markers:
            while pending or isolated:
                if isolated:  # a task that was running when a worker died: alone
                    batch, workers = [isolated.pop(0)], 1
                else:
                    batch, workers, pending = pending, min(self.jobs, len(pending)), []
                finished: set[int] = set()
                broken = yield from self._batch(work, tasks, batch, workers, markers, finished)
                if broken is None:
                    continue
                left = [i for i in batch if i not in finished]
                if workers == 1 and len(batch) == 1:  # it died alone: this task kills it
                    yield batch[0], Failure(broken, died=True)
                    continue
                suspects = self._suspects(left, markers) or set(left)
                isolated += [i for i in left if i in suspects]
                pending += [i for i in left if i not in suspects]

    def _batch(self, work, tasks, batch, workers, markers, finished):
        """Run ``batch`` in one executor; yields outcomes, returns why the pool broke (or None)."""
        broken = None
        before = set(mp.active_children())
        ex = ProcessPoolExecutor(
            max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_worker_start,
            initargs=(os.getpid(), self.initializer, self.initargs),
        )  # fmt: skip
        try:
            futures = {ex.submit(_run_marked, work, markers, i, tasks[i]): i for i in batch}
            for f in as_completed(futures):
                i = futures[f]
                try:
                    outcome = f.result()
                except BrokenProcessPool as exc:
                    broken = str(exc) or "a worker process died"
                    continue
                except Exception as exc:  # noqa: BLE001 - e.g. a task that does not pickle
                    outcome = Failure(f"{type(exc).__name__}: {exc}", traceback.format_exc())
                finished.add(i)
                yield i, outcome
        except BaseException:  # Ctrl-C, or the caller closed the generator: stop now
            _abort(ex, set(mp.active_children()) - before)
            raise
        ex.shutdown(wait=True)
        return broken

    @staticmethod
    def _suspects(left: list[int], markers: str) -> set[int]:
        """The tasks of ``left`` that were running when the pool broke (their markers)."""
        out = set()
        for i in left:
            marker = Path(markers) / f"{i}.running"
            if marker.exists():
                out.add(i)
            marker.unlink(missing_ok=True)
        return out


def _abort(ex: ProcessPoolExecutor, workers: set) -> None:
    """Cancel the tasks not started and kill the workers (the tasks running are lost)."""
    ex.shutdown(wait=False, cancel_futures=True)
    for p in workers:
        with contextlib.suppress(OSError, ValueError):
            p.kill()
    for p in workers:
        p.join(timeout=5)
    ex.shutdown(wait=True)


__all__ = ["Failure", "ProcessPool", "die_with_parent", "remove_dead_pool_folders"]
