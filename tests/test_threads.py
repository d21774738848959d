"""pingrasp.nlp.threads: CasADi's IPOPT (MUMPS) solves on one BLAS thread."""

import pytest

from pingrasp.nlp import threads
from pingrasp.study.scenario import Scenario


@pytest.fixture
def casadi_openblas():
    """CasADi's bundled OpenBLAS, set to 2 threads for the test and limited afresh after."""
    lib = threads.casadi_openblas()
    if lib is None:
        pytest.skip("this CasADi wheel bundles no OpenBLAS")
    lib.openblas_set_num_threads(2)
    threads.limit_solver_threads.cache_clear()
    yield lib
    threads.limit_solver_threads.cache_clear()
    threads.limit_solver_threads()


def test_limiting_sets_casadis_openblas_to_one_thread_and_says_so(casadi_openblas):
    assert casadi_openblas.openblas_get_num_threads() == 2
    assert threads.limit_solver_threads() == threads.SOLVER_THREADS == 1
    assert casadi_openblas.openblas_get_num_threads() == 1


def test_making_a_problems_ipopt_solvers_limits_the_threads(casadi_openblas):
    from pingrasp.study.solver import Solver

    Solver().problem(Scenario.load("tripod").replace(model="full", objective="j1"))
    assert casadi_openblas.openblas_get_num_threads() == 1
