"""Measuring: summaries of repeated timings, log-log fits, and what machine this ran on.

A figure is the median of repeated runs, reported with its minimum and its
interquartile range (IQR = Q3 - Q1, quartiles by linear interpolation), so that
a reader of a table measured on a shared, noisy machine can see the spread.
"""

from __future__ import annotations

import datetime as dt
import os
import platform
import subprocess
import sys
import time
import timeit
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass
class Summary:
    """Median, minimum, quartiles and count of repeated measurements (units of the values)."""

    median: float
    min: float
    q1: float
    q3: float
    n: int

    @classmethod
    def of(cls, values) -> Summary:
        v = np.asarray([float(x) for x in values], dtype=float)
        if v.size == 0:
            return cls(float("nan"), float("nan"), float("nan"), float("nan"), 0)
        q1, med, q3 = np.percentile(v, [25, 50, 75])
        return cls(float(med), float(v.min()), float(q1), float(q3), int(v.size))

    @property
    def iqr(self) -> float:
        return self.q3 - self.q1

    def scaled(self, factor: float) -> Summary:
        return Summary(
            self.median * factor, self.min * factor, self.q1 * factor, self.q3 * factor, self.n
        )

    def text(self, digits: int = 3) -> str:
        """'median (min, IQR)' as a table cell."""
        if self.n == 0:
            return "-"
        if self.n == 1:
            return f"{_g(self.median, digits)} (n=1)"
        return f"{_g(self.median, digits)} ({_g(self.min, digits)}, {_g(self.iqr, digits)})"


def _g(x: float, digits: int) -> str:
    if not np.isfinite(x):
        return str(x)
    if x != 0 and (abs(x) >= 1e5 or abs(x) < 1e-3):
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}g}"


def process_and_children_cpu() -> float:
    """CPU seconds (user and system) of this process and of its finished children (a
    sweep's or a plan's worker processes, joined before the caller reads this)."""
    import resource

    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def timed(fn, *args, **kwargs):
    """(result, wall [s], process CPU [s]) of one call."""
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0, time.process_time() - c0


def per_call(fn, loops: int, repeats: int) -> Summary:
    """Seconds per call of ``fn()``: ``repeats`` timeit runs of ``loops`` calls each."""
    fn()  # warm up (first-call allocations, lazy imports)
    runs = timeit.repeat(fn, number=loops, repeat=repeats)
    return Summary.of([r / loops for r in runs])


def loglog_slope(x, y) -> float:
    """Least-squares exponent a of y ~ c x^a (slope of log y against log x)."""
    x, y = np.log(np.asarray(x, float)), np.log(np.asarray(y, float))
    if len(x) < 2:
        return float("nan")
    return float(np.polyfit(x, y, 1)[0])


# -- the machine --------------------------------------------------------------------------------


def cpu_info() -> dict:
    """CPU model name and core counts from /proc/cpuinfo (else platform's answer)."""
    model, physical, logical = None, set(), 0
    try:
        phys_id = core_id = None
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = (s.strip() for s in line.partition(":"))
            if key == "model name" and model is None:
                model = value
            elif key == "processor":
                logical += 1
            elif key == "physical id":
                phys_id = value
            elif key == "core id":
                core_id = value
                physical.add((phys_id, core_id))
    except OSError:
        pass
    return {
        "model": model or platform.processor() or platform.machine() or "unknown",
        "logical_cpus": logical or os.cpu_count(),
        "physical_cores": len(physical) or None,
        "usable_cpus": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
    }


def git_commit(repo: Path) -> str:
    """HEAD of the repository, '+dirty' when the tree has uncommitted changes."""
    try:
        git = ["git", "-C", str(repo)]
        head = subprocess.run(
            [*git, "rev-parse", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            [*git, "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        return head + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def versions() -> dict:
    out = {"python": platform.python_version()}
    for name in ("casadi", "pinocchio", "numpy", "scipy"):
        try:
            out[name] = getattr(__import__(name), "__version__", "unknown")
        except ImportError:
            out[name] = None
    return out


def load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def now() -> str:
    return dt.datetime.now(dt.timezone.utc).astimezone().isoformat(timespec="seconds")


def python_command() -> str:
    return " ".join([Path(sys.executable).name, *sys.argv])
