"""The studies' progress bar (pingrasp.study.progress)."""

from __future__ import annotations

import io

from pingrasp.study.progress import ProgressBar


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_draws_on_a_terminal_only():
    tty = Terminal()
    bar = ProgressBar(4, stream=tty, done=1)
    bar.advance("row b: converged")
    assert bar.text().startswith("[" + "#" * 12 + "." * 12 + "] 2/4 0:00")
    assert tty.getvalue().startswith("\r[") and "row b: converged" in tty.getvalue()
    bar.close()
    assert tty.getvalue().endswith("\n")
    pipe = io.StringIO()
    quiet = ProgressBar(4, stream=pipe)
    quiet.advance("x")
    quiet.close()
    assert pipe.getvalue() == "" and quiet.done == 1
