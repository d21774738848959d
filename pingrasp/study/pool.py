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
"""

from __future__ import annotations

import multiprocessing as mp
import os
import tempfile
import traceback
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path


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
        with tempfile.TemporaryDirectory(prefix="pingrasp-pool-") as markers:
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
        ctx = mp.get_context("spawn")
        with ProcessPoolExecutor(
            max_workers=workers, mp_context=ctx, initializer=self.initializer,
            initargs=self.initargs,
        ) as ex:  # fmt: skip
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


__all__ = ["Failure", "ProcessPool"]
