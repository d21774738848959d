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


def casadi_openblas() -> ctypes.CDLL | None:
    """The OpenBLAS CasADi bundles (the one MUMPS calls), or None where CasADi bundles
    none (another platform's wheel, or a build that uses the system's BLAS)."""
    import casadi

    for path in sorted(Path(casadi.__file__).parent.glob("libcasadi-tp-openblas*")):
        try:
            lib = ctypes.CDLL(str(path))
        except OSError:  # not loadable here
            continue
        if all(hasattr(lib, f"openblas_{op}_num_threads") for op in ("set", "get")):
            return lib
    return None


@functools.cache
def limit_solver_threads() -> int | None:
    """Set CasADi's bundled OpenBLAS to :data:`SOLVER_THREADS`; its thread count after,
    or None where there is none (:func:`casadi_openblas`: nothing is changed then)."""
    lib = casadi_openblas()
    if lib is None:
        return None
    lib.openblas_set_num_threads(ctypes.c_int(SOLVER_THREADS))
    return int(lib.openblas_get_num_threads())


__all__ = ["SOLVER_THREADS", "casadi_openblas", "limit_solver_threads"]
