"""What the commands share: exit codes, the user error, optional modules, the user's files.

Every command that writes checks its outputs with :func:`writable_dir` (a folder
it writes into, made if missing) or :func:`writable_file` (a file it writes)
before any work starts, so a path that cannot be written is one line naming the
option and the path, exit 2, not a traceback after the solve.
"""

from __future__ import annotations

import importlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from ..exceptions import PingraspError

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
DEFAULT_OUT = "pingrasp-out"


class UserError(PingraspError):
    """A mistake in what the user asked for, found by the command line; ``hints`` follow it."""

    def __init__(self, message: str, *hints: str):
        super().__init__(message)
        self.hints = list(hints)


def library_module(module: str, option: str):
    """``pingrasp.<module>``, imported when an option asks for it (a missing one: UserError)."""
    try:
        return importlib.import_module(f"pingrasp.{module}")
    except ModuleNotFoundError as exc:
        if exc.name == f"pingrasp.{module}":
            raise UserError(
                f"{option} needs the module pingrasp.{module}, which this installation lacks"
            ) from None
        raise UserError(
            f"{option} needs pingrasp.{module}, which cannot import {exc.name!r} "
            f"(install it: pip install {exc.name})"
        ) from None


def exporters(html: str | None, png: str | None) -> list[tuple[Callable, Path, str]]:
    """The requested exports, resolved before any solve so a missing module or a path
    that cannot be written fails fast."""
    out = []
    if html:
        export = library_module("viz.html", "--html").export_html
        out.append((export, writable_file(html, "--html"), "HTML scene"))
    if png:
        export = library_module("viz.figures", "--png").grasp_figure
        out.append((export, writable_file(png, "--png"), "figure"))
    return out


def writable_dir(path: str | Path, option: str) -> Path:
    """``path`` as a folder a command can write into, checked now (it is made later if
    missing): it, or else its nearest existing parent, must be a folder in which a file
    can be created.  Anything else is a :class:`UserError` naming ``option`` and the path."""
    p = Path(path)
    check_folder(p, f"{option} {path}")
    return p


def writable_file(path: str | Path, option: str) -> Path:
    """``path`` as a file a command can write (replacing it if it exists), checked now:
    not a folder, not read-only, and in a folder :func:`writable_dir` accepts."""
    p = Path(path)
    what = f"{option} {path}"
    if p.is_dir():
        raise UserError(f"{what}: is a folder, not a file")
    if p.is_file() and not os.access(p, os.W_OK):
        raise UserError(f"{what}: the file exists and is read-only")
    check_folder(p.parent, what)
    return p


def check_folder(folder: Path, what: str) -> None:
    """``folder``, or its nearest existing parent, is a folder that takes a new file."""
    existing = folder
    while not existing.exists():
        if existing.is_symlink():
            raise UserError(f"{what}: {existing} is a broken symbolic link")
        existing = existing.parent
    if not existing.is_dir():
        raise UserError(f"{what}: {existing} exists and is not a folder")
    try:  # a new file in it: what the writes will do (ACLs, read-only mounts, ...)
        fd, probe = tempfile.mkstemp(dir=existing, prefix=".pingrasp-", suffix=".probe")
    except OSError as exc:
        raise UserError(f"{what}: cannot write in {existing} ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)


def synergy_path(value: str | None) -> Path | None:
    """An explicit --synergy-file, checked now so the error names the option."""
    if value is None:
        return None
    from ..synergies import find_synergies

    try:
        return find_synergies(value)
    except PingraspError as exc:
        raise UserError(f"--synergy-file: {exc}") from None


def missing_matrix(*hints: str) -> UserError:
    """The library's "no synergy matrix" error (where Santello's comes from), with ``hints``."""
    from ..synergies import load_synergies

    try:
        load_synergies()
    except PingraspError as exc:
        return UserError(str(exc), *hints)
    raise AssertionError("load_synergies found a matrix")  # pragma: no cover


def load_result(path: str):
    """GraspResult.load, with anything else wrong with the files as a user error."""
    from ..result import GraspResult

    try:
        return GraspResult.load(path)
    except PingraspError:
        raise
    except (OSError, ValueError, TypeError, KeyError, AttributeError) as exc:
        raise UserError(
            f"{path}: not a valid pingrasp result ({type(exc).__name__}: {exc})"
        ) from None
