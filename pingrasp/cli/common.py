"""What the commands share: exit codes, the user error, optional modules, the user's files."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path

from ..exceptions import PingraspError

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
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
    """The requested exports, resolved before any solve so a missing module fails fast."""
    out = []
    if html:
        export = library_module("viz.html", "--html").export_html
        out.append((export, Path(html), "HTML scene"))
    if png:
        export = library_module("viz.figures", "--png").grasp_figure
        out.append((export, Path(png), "figure"))
    return out


def synergy_path(value: str | None) -> Path | None:
    """An explicit --synergy-file, checked now so the error names the option."""
    if value is None:
        return None
    from ..synergies.basis import find_synergies

    try:
        return find_synergies(value)
    except PingraspError as exc:
        raise UserError(f"--synergy-file: {exc}") from None


def missing_matrix(*hints: str) -> UserError:
    """The library's "no synergy matrix" error (where Santello's comes from), with ``hints``."""
    from ..synergies.basis import load_synergies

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
