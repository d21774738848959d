"""IPOPT's linear algebra on one thread.

CasADi's IPOPT factorises its KKT systems with MUMPS, whose dense kernels call the
OpenBLAS CasADi bundles (``libcasadi-tp-openblas``).  That OpenBLAS starts one thread
per CPU; on this package's KKT systems (a few hundred rows) the extra threads only
spin: on the tripod plan in hold mode (30 attempts, one process, 2 CPUs) they cost
4.2 s of system time and 50 % more CPU time for the same wall time and the same
iterates (benchmarks/plan.py measures the plan's rates).  A process-parallel run (a
plan's or a sweep's workers) then has its workers' spinning threads compete for the
cores the other workers solve on.

:func:`limit_solver_threads` sets that OpenBLAS to :data:`SOLVER_THREADS` thread(s),
once per process, before the first IPOPT solver is made (the library is the one
MUMPS loads: the same file, loaded once).  It does not touch NumPy's BLAS nor the
environment.  One thread everywhere also makes a solve's last digits the same on
every machine and in every worker, whatever its CPU count (the summation order of
a multi-threaded BLAS depends on its thread count).
"""

from __future__ import annotations

import ctypes
import functools
from pathlib import Path

#: the BLAS threads of CasADi's IPOPT (MUMPS)
SOLVER_THREADS = 1


@functools.cache
def limit_solver_threads() -> int | None:
    """Set CasADi's bundled OpenBLAS to :data:`SOLVER_THREADS`; its thread count after,
    or None where CasADi bundles no OpenBLAS (another platform's wheel, or a build that
    uses the system's BLAS: nothing is changed then)."""
    import casadi

    folder = Path(casadi.__file__).parent
    for path in sorted(folder.glob("libcasadi-tp-openblas*")):
        try:
            lib = ctypes.CDLL(str(path))
            lib.openblas_set_num_threads(ctypes.c_int(SOLVER_THREADS))
            return int(lib.openblas_get_num_threads())
        except (OSError, AttributeError):  # not loadable here, or no such symbol
            continue
    return None


__all__ = ["SOLVER_THREADS", "limit_solver_threads"]
