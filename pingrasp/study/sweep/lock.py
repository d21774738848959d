"""One sweep per folder at a time: a lock file in the sweep's folder.

:func:`sweep_lock` holds ``<out_dir>/.pingrasp-sweep.lock`` for as long as its block
runs (:func:`~pingrasp.study.sweep.run.run_sweep` holds it while it plans and solves).
A second sweep into the same folder fails at once with :class:`SweepBusy`, which
names the folder and the owner's pid, before it solves anything.

The lock is ``flock`` on the open file (POSIX): the kernel releases it when its
process ends, however it ends (``kill -9`` too), so a dead owner never leaves it
stuck; the file stays in the folder and holds the last owner's pid and start time
for the message.  Where ``fcntl`` is missing (Windows) the file itself is the lock,
made with ``O_EXCL``, and a file whose pid is no longer alive is taken over.

Within one process the lock is re-entrant per thread (a caller that holds it, e.g.
to write its tables and plot under the same lock, may call ``run_sweep`` inside);
another thread of the same process is refused like another process.
"""

from __future__ import annotations

import os
import socket
import threading
import time
from contextlib import contextmanager, suppress
from pathlib import Path

from ...exceptions import PingraspError
from ...result import process_alive

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

LOCK_NAME = ".pingrasp-sweep.lock"

_HELD: dict[tuple[str, int], list] = {}  # (lock path, thread) -> [depth, fd]
_GUARD = threading.Lock()


class SweepBusy(PingraspError):
    """Another sweep is running in this folder (``folder``, its ``pid`` when known)."""

    def __init__(self, folder, pid: int | None, since: str | None = None):
        self.folder, self.pid = str(folder), pid
        who = f"pid {pid}" if pid else "pid unknown"
        when = f", since {since}" if since else ""
        super().__init__(
            f"{self.folder}: another sweep is running in this folder ({who}{when}); wait for "
            "it to end or sweep into another folder"
        )


def lock_path(out_dir: str | Path) -> Path:
    """The lock file of a sweep folder."""
    return Path(os.path.realpath(out_dir)) / LOCK_NAME


def _owner(path: Path) -> tuple[int | None, str | None]:
    """(pid, start time) written in a lock file, (None, None) when it says nothing."""
    try:
        words = path.read_text(encoding="utf-8").split()
    except (OSError, UnicodeDecodeError):
        return None, None
    pid = int(words[0]) if words and words[0].isdigit() else None
    return pid, (words[2] if len(words) > 2 else None)


def _stamp(fd: int) -> None:
    """Write this process's pid, host and start time into the held lock file."""
    os.ftruncate(fd, 0)
    text = f"{os.getpid()} {socket.gethostname()} {time.strftime('%Y-%m-%dT%H:%M:%S')}\n"
    os.lseek(fd, 0, os.SEEK_SET)
    os.write(fd, text.encode())


def _try_flock(path: Path) -> int | None:
    """The locked file's descriptor, or None when another holds it."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    except BaseException:
        os.close(fd)
        raise
    return fd


def _try_exclusive(path: Path) -> int | None:  # pragma: no cover - Windows
    """Without fcntl: the lock is the file, made with O_EXCL; a dead owner's is taken over."""
    try:
        return os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o666)
    except FileExistsError:
        pid, _ = _owner(path)
        if pid is not None and not process_alive(pid):
            with suppress(OSError):
                os.unlink(path)
        return None


def acquire(out_dir: str | Path, wait_for_pid: float = 1.0) -> int:
    """Take the folder's lock (a file descriptor to pass to :func:`release`), or raise
    :class:`SweepBusy` at once (after at most ``wait_for_pid`` seconds spent reading the
    owner's pid, which an owner writes just after it takes the lock)."""
    path = lock_path(out_dir)
    try_lock = _try_flock if fcntl is not None else _try_exclusive
    deadline = time.monotonic() + wait_for_pid
    while True:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd = try_lock(path)
        except OSError as exc:  # e.g. a read-only folder
            raise PingraspError(f"{path}: cannot lock the sweep's folder "
                                f"({exc.strerror or exc})") from None  # fmt: skip
        if fd is not None:
            _stamp(fd)
            return fd
        pid, since = _owner(path)  # a dead pid: the last owner's, the new one not written yet
        if (pid is not None and process_alive(pid)) or time.monotonic() > deadline:
            raise SweepBusy(path.parent, pid, since)
        time.sleep(0.05)


def release(fd: int, out_dir: str | Path) -> None:
    """Give the lock back (its file stays, emptied, with flock)."""
    with suppress(OSError):
        os.ftruncate(fd, 0)
    os.close(fd)  # closing the file releases the flock
    if fcntl is None:  # pragma: no cover - Windows: the file is the lock
        with suppress(OSError):
            os.unlink(lock_path(out_dir))


@contextmanager
def sweep_lock(out_dir: str | Path):
    """Hold the sweep lock of ``out_dir`` while the block runs (see the module docstring);
    yields the lock file's path.  Raises :class:`SweepBusy` when another sweep holds it."""
    key = (str(lock_path(out_dir)), threading.get_ident())
    with _GUARD:
        held = _HELD.get(key)
        if held is not None:
            held[0] += 1
    if held is None:
        fd = acquire(out_dir)
        with _GUARD:
            held = _HELD[key] = [1, fd]
    try:
        yield Path(key[0])
    finally:
        with _GUARD:
            held[0] -= 1
            last = held[0] == 0
            if last:
                del _HELD[key]
        if last:
            release(held[1], out_dir)


__all__ = ["LOCK_NAME", "SweepBusy", "acquire", "lock_path", "release", "sweep_lock"]
