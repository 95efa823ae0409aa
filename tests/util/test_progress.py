"""Progress bars only on a terminal."""
from __future__ import annotations

import io

from linearity._util.progress import Progress, progress_for


class Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_no_output_when_not_a_tty():
    s = io.StringIO()
    with Progress("sweep", stream=s) as p:
        for k in range(5):
            p(k + 1, 5, "x")
    assert s.getvalue() == ""
    assert progress_for(True) is None or progress_for(True).enabled  # pytest's stderr is no TTY


def test_bar_on_a_tty_ends_complete_and_is_cleared():
    s = Tty()
    with Progress("sweep", stream=s, interval=0.0) as p:
        for k in range(4):
            p(k + 1, 4, f"M3={k}")
    out = s.getvalue()
    assert "\r" in out and "sweep [" in out and "4/4 M3=3" in out
    assert out.endswith("\r\033[K")                      # cleared at the end
    s2 = Tty()
    with Progress(stream=s2, enabled=False) as p:
        p(1, 1)
    assert s2.getvalue() == ""
