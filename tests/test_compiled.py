"""pingrasp.nlp.compiled: an NLP's derivatives compiled to C give the same solve, are kept
in the cache folder and loaded from there, and a missing compiler is one clear error."""

import shutil
from dataclasses import replace

import numpy as np
import pytest

from pingrasp.exceptions import PingraspError
from pingrasp.nlp import compiled
from pingrasp.nlp.options import SolverOptions
from pingrasp.study.scenario import Scenario
from pingrasp.study.solver import Solver

pytestmark = pytest.mark.skipif(
    not shutil.which("gcc") and not shutil.which("cc"),
    reason="no C compiler on this machine",
)


def _paper_tripod(compile_: bool):
    """The paper's 1-node tripod (full model: no synergy file needed), built."""
    sc = Scenario.load("tripod").replace(model="full", nodes=1)
    sc = sc.replace(solver=replace(sc.solver, compile=compile_))
    return Solver().problem(sc), sc


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("PINGRASP_CACHE", str(tmp_path))
    return tmp_path / "compiled"


def test_compiled_derivatives_give_the_same_solve_and_are_cached(cache, monkeypatch):
    plain, sc = _paper_tripod(False)
    fast, _ = _paper_tripod(True)
    assert len(list(cache.glob("*.so"))) == 1  # one NLP, one library; no temporary left
    assert list(cache.iterdir()) == list(cache.glob("*.so"))
    obj, q0 = sc.make_object(), sc.initial_configuration(plain.hand)
    a, b = plain.solve(obj, q0), fast.solve(obj, q0)
    assert a.converged and b.converged and a.iterations == b.iterations
    np.testing.assert_array_equal(a.x, b.x)  # the same operations: the same numbers

    def no_compile(*args):
        raise AssertionError("compiled again")

    monkeypatch.setattr(compiled, "compile_library", no_compile)
    again, _ = _paper_tripod(True)  # a later build of the same NLP loads the library
    np.testing.assert_array_equal(again.solve(obj, q0).x, b.x)


def test_no_compiler_is_one_clear_error(cache, monkeypatch):
    monkeypatch.setenv("CC", "/nowhere/cc")
    with pytest.raises(PingraspError, match=r"needs a C compiler.*'/nowhere/cc'"):
        compiled.compiler()


def test_an_unwritable_cache_is_one_clear_error(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("PINGRASP_CACHE", str(blocker))
    with pytest.raises(PingraspError, match="cannot write compiled code there"):
        compiled.compile_library("int x;", compiled.compiler(), compiled.cache_folder() / "a.so")


def test_code_the_compiler_rejects_is_reported_with_its_message(cache):
    with pytest.raises(PingraspError, match="could not compile the NLP's derivatives"):
        compiled.compile_library("this is not C", compiled.compiler(), cache / "bad.so")
    assert not (cache / "bad.so").exists() and not list(cache.glob("build-*"))


def test_the_cache_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("PINGRASP_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert compiled.cache_folder() == tmp_path / "pingrasp" / "compiled"
    monkeypatch.setenv("PINGRASP_CACHE", str(tmp_path / "c"))
    assert compiled.cache_folder() == tmp_path / "c" / "compiled"


def test_compile_is_not_part_of_the_ipopt_options():
    """The settings hash of sweeps and plans holds SolverOptions.ipopt(): a compiled run
    resumes an uncompiled one's rows (its grasps are the same)."""
    assert SolverOptions(compile=True).ipopt() == SolverOptions().ipopt()
