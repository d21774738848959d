"""The studies' process pool (pingrasp.study.pool): outcomes, crash isolation, worker state."""

from __future__ import annotations

import os

import pytest

from pingrasp.study.pool import Failure, ProcessPool

_OFFSET = 0  # set in each worker by _start


def _square_or_die(task):
    """Work of the tests: task**2; "die" kills its process, "raise" raises."""
    if task == "die":
        os._exit(3)  # a crash in native code, as the worker's parent sees it
    if task == "raise":
        raise ValueError("this task raises")
    return task * task, os.getpid()


def _start(offset: int) -> None:
    global _OFFSET
    _OFFSET = offset


def _offset_plus(task: int) -> int:
    return _OFFSET + task


def test_every_task_gives_its_outcome_in_workers():
    out = dict(ProcessPool(2).run(_square_or_die, [1, 2, 3, 4, 5]))
    assert sorted(out) == [0, 1, 2, 3, 4]
    assert [out[i][0] for i in range(5)] == [1, 4, 9, 16, 25]
    assert all(pid != os.getpid() for _, pid in out.values())


def test_a_task_that_kills_its_process_is_retried_alone_and_the_others_go_on():
    tasks = [1, 2, "die", 3, 4, 5]
    out = dict(ProcessPool(2).run(_square_or_die, tasks))
    assert sorted(out) == list(range(len(tasks))), "one outcome per task"
    died = out[2]
    assert isinstance(died, Failure) and died.died and died.error
    assert [out[i][0] for i in (0, 1, 3, 4, 5)] == [1, 4, 9, 16, 25]


def test_an_exception_that_reaches_the_pool_is_a_failure_with_its_traceback():
    out = dict(ProcessPool(2).run(_square_or_die, [3, "raise"]))
    assert out[0][0] == 9
    assert isinstance(out[1], Failure) and not out[1].died
    assert "ValueError: this task raises" in out[1].error and "Traceback" in out[1].traceback


def test_the_initializer_sets_up_each_worker():
    out = dict(ProcessPool(2, initializer=_start, initargs=(100,)).run(_offset_plus, [1, 2, 3]))
    assert out == {0: 101, 1: 102, 2: 103}
    assert _OFFSET == 0, "this process is not a worker"


def test_jobs_must_be_positive():
    with pytest.raises(ValueError, match="jobs"):
        ProcessPool(0)
