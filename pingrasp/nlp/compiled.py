"""Compiled derivatives: an NLP's gradient, constraint Jacobian and Lagrangian Hessian as
machine code (``[solver] compile = true``, ``pingrasp plan --compile``).

CasADi evaluates the functions IPOPT calls at every iteration with its virtual machine.
With ``compile`` on, :func:`compiled_derivatives` writes the three derivative functions
that CasADi's IPOPT interface made for an NLP (``nlp_grad_f``, ``nlp_jac_g``,
``nlp_hess_l``) as C (CasADi's code generator), compiles them with the machine's C
compiler into a shared library, and loads them (``casadi.external``), and the problem's
IPOPT instances use those.  The code does the same operations in the same order: the
same numbers, hence the same iterates and results (a test compares them), faster (the
tripod hold problem's Hessian: about 4 times; docs/benchmarks_plan.md measures the plan).

Compiling takes long (tens of seconds at ``-O1`` for a hold problem's Hessian), so the
library is kept in a cache folder (``$PINGRASP_CACHE``, else ``$XDG_CACHE_HOME/pingrasp``,
else ``~/.cache/pingrasp``; subfolder ``compiled``) under the sha256 of its source, the
compiler's version and the flags: a later process (a plan's workers, the next run)
that builds the same NLP loads it at once.  A library is written to a temporary file
and renamed into place, so two workers compiling the same NLP at once leave one
complete library.  The compiler: ``$CC``, else ``gcc``, else ``cc`` on the PATH.
"""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from ..exceptions import PingraspError

#: the compiler's flags: -O1 (-O0 compiled the tripod hold problem 3.5 times faster but
#: its code saved a third less time; -O2 only compiles longer)
FLAGS = ("-O1", "-shared", "-fPIC")


def cache_folder() -> Path:
    """Where compiled libraries are kept (see the module docstring)."""
    root = os.environ.get("PINGRASP_CACHE")
    if root:
        return Path(root).expanduser() / "compiled"
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "pingrasp" / "compiled"


def compiler() -> str:
    """The C compiler: ``$CC``, else gcc, else cc; a PingraspError when there is none."""
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cc or not shutil.which(cc):
        raise PingraspError(
            "compile = true needs a C compiler: none found ($CC is "
            f"{os.environ.get('CC')!r}; gcc and cc are not on the PATH); install gcc or "
            "set compile = false"
        )
    return cc


@functools.cache
def compiler_version(cc: str) -> str:
    """The first line of ``cc --version`` (part of a library's key)."""
    try:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError) as exc:
        raise PingraspError(f"the C compiler {cc!r} does not run: {exc}") from None
    return (out.stdout or out.stderr).splitlines()[0] if (out.stdout or out.stderr) else cc


def library_key(source: str, cc: str) -> str:
    """sha256 of the C source, the compiler's version, the flags and CasADi's version."""
    text = "\n".join([source, compiler_version(cc), " ".join(FLAGS), ca.__version__])
    return hashlib.sha256(text.encode()).hexdigest()


def compiled_derivatives(functions: dict[str, ca.Function]) -> dict[str, ca.Function]:
    """The ``functions`` (by nlpsol option name: ``grad_f``, ``jac_g``, ``hess_lag``) as
    compiled code, from the cache or compiled now (module docstring)."""
    gen = ca.CodeGenerator("pingrasp_derivatives", {"with_header": False})
    for f in functions.values():
        gen.add(f)
    source = gen.dump()
    cc = compiler()
    library = cache_folder() / f"{library_key(source, cc)}.so"
    if not library.exists():
        compile_library(source, cc, library)
    return {key: ca.external(f.name(), str(library)) for key, f in functions.items()}


def compile_library(source: str, cc: str, library: Path) -> None:
    """Compile ``source`` into ``library`` (atomically: a temporary file renamed)."""
    try:
        library.parent.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix="build-", dir=library.parent))
    except OSError as exc:
        raise PingraspError(
            f"{library.parent}: cannot write compiled code there ({exc.strerror or exc}); "
            "set $PINGRASP_CACHE to a writable folder"
        ) from None
    try:
        c_file, so_file = work / "derivatives.c", work / library.name
        c_file.write_text(source)
        run = subprocess.run([cc, *FLAGS, "-o", str(so_file), str(c_file), "-lm"],
                             capture_output=True, text=True)  # fmt: skip
        if run.returncode != 0:
            tail = "\n".join(run.stderr.strip().splitlines()[-5:])
            raise PingraspError(f"{cc} could not compile the NLP's derivatives:\n{tail}")
        os.replace(so_file, library)
    finally:
        shutil.rmtree(work, ignore_errors=True)


__all__ = ["FLAGS", "cache_folder", "compile_library", "compiled_derivatives", "compiler",
           "library_key"]  # fmt: skip
