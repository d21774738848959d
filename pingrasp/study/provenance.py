"""Provenance of computed results: which code, which files, which libraries, which machine.

One helper for every study (the sweep's rows, a derived basis's sidecar): the digest
of the code that decides the numbers, file digests, library versions, the CPU and the
time.  Nothing here changes a number; it records where one came from.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import platform
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]
# presentation only: these never change a computed number
PRESENTATION = ("cli", "viz")


def file_digest(path: str | Path | None) -> str | None:
    """sha256 of a file's bytes, or None when there is no such file."""
    if path is None or not Path(path).is_file():
        return None
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def code_files() -> list[Path]:
    """pingrasp's source files that decide results, and its hands' files, in a fixed order."""
    files = [
        p for p in sorted(PACKAGE.rglob("*.py"))
        if p.relative_to(PACKAGE).parts[0] not in PRESENTATION
    ]  # fmt: skip
    return files + [p for p in sorted((PACKAGE / "hands").glob("*")) if p.is_file()]


def code_digest() -> str:
    """sha256 over :func:`code_files` (names and bytes): which code made a result."""
    h = hashlib.sha256()
    for p in code_files():
        h.update(p.relative_to(PACKAGE).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def versions() -> dict:
    """Versions of Python, pingrasp and the libraries that decide the numbers."""
    out = {"python": platform.python_version()}
    for name in ("pingrasp", "casadi", "pinocchio", "coal", "numpy"):
        try:
            out[name] = getattr(__import__(name), "__version__", "unknown")
        except ImportError:  # pragma: no cover
            out[name] = None
    return out


def cpu_model() -> str:
    """The machine's CPU as /proc/cpuinfo names it (else platform's answer)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.split(":")[0].strip() in ("model name", "Hardware", "cpu model"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def now() -> str:
    """The local time with its UTC offset, to the second (ISO 8601)."""
    return _dt.datetime.now(_dt.timezone.utc).astimezone().isoformat(timespec="seconds")
