"""A one-line progress bar on a terminal: ``[#####.....] 12/64 0:45  <what is running>``.

Shared by the studies (the sweep, derive): it draws only when its stream is a TTY,
so logs and pipes stay clean.  Times are wall-clock seconds since the bar was made.
"""

from __future__ import annotations

import os
import sys
import time

WIDTH = 24  # characters of the bar itself


def isatty(stream) -> bool:
    """Whether ``stream`` is a terminal (False for anything without ``isatty``)."""
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


class ProgressBar:
    """``done`` of ``total`` steps, the elapsed time and a label, redrawn in place on stderr."""

    def __init__(self, total: int, enabled: bool = True, stream=None, done: int = 0):
        self.stream = stream or sys.stderr
        self.enabled = bool(enabled) and total > 0 and isatty(self.stream)
        self.total, self.done, self.t0 = total, done, time.perf_counter()
        self.current = ""

    def text(self) -> str:
        """The line as drawn (without the terminal's width cut)."""
        filled = int(WIDTH * self.done / self.total) if self.total else WIDTH
        elapsed = int(time.perf_counter() - self.t0)
        return (
            f"[{'#' * filled}{'.' * (WIDTH - filled)}] {self.done}/{self.total} "
            f"{elapsed // 60}:{elapsed % 60:02d}  {self.current}"
        )

    def show(self, current: str | None = None) -> None:
        """Redraw, with a new label when one is given."""
        if current is not None:
            self.current = current
        if not self.enabled:
            return
        try:
            cols = os.get_terminal_size(self.stream.fileno()).columns
        except (OSError, ValueError, AttributeError):
            cols = 100
        self.stream.write("\r" + self.text()[: cols - 1].ljust(cols - 1))
        self.stream.flush()

    def advance(self, current: str) -> None:
        """One more step done; ``current`` says which."""
        self.done += 1
        self.show(current)

    def close(self) -> None:
        """End the line (the bar stays as it was last drawn)."""
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


__all__ = ["ProgressBar", "isatty"]
