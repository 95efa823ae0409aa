"""Progress bars for slow commands, on a terminal only.

One line on stderr, redrawn in place (``\\r``) at most every ``interval`` seconds and once at
the end, then cleared.  When stderr is not a TTY (a log file, a pipe, CI) nothing at all is
written, so logs never collect ``\\r`` bars.  A :class:`Progress` is a callable
``(done, total, note="")``, the signature the sweep and the parallel map report with.
"""
from __future__ import annotations

import sys
import time
from typing import Self, TextIO

from .text import printable


def is_tty(stream: TextIO | None = None) -> bool:
    """True when ``stream`` (default stderr) is an interactive terminal."""
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # closed or replaced streams
        return False


class Progress:
    """``Progress(label)(done, total, note)``: a bar ``label [####....] done/total note``.

    ``enabled``: None (default) means "stderr is a TTY"; False never draws (e.g. under
    ``--json``).  Use as a context manager, or call :meth:`close`, to clear the line."""

    width = 30

    def __init__(self, label: str = "", enabled: bool | None = None, stream: TextIO | None = None,
                 interval: float = 0.1):
        self.stream = sys.stderr if stream is None else stream
        self.enabled = is_tty(self.stream) if enabled is None else bool(enabled)
        self.label = label
        self.interval = interval
        self._last = 0.0
        self._drawn = False

    def __call__(self, done: int, total: int, note: str = "") -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if done < total and now - self._last < self.interval:
            return
        self._last = now
        k = int(self.width * done / max(total, 1))
        bar = "#" * k + "." * (self.width - k)
        head = f"{self.label} " if self.label else ""
        line = f"{head}[{bar}] {done}/{total} {printable(note)}"[:200]
        self.stream.write(f"\r\033[K{line}")
        self.stream.flush()
        self._drawn = True

    def note(self, message: str) -> None:
        """A one-line status ``label: message`` in place of the bar (same TTY and rate rules)."""
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self._last < self.interval:
            return
        self._last = now
        head = f"{self.label}: " if self.label else ""
        self.stream.write(f"\r\033[K{head}{printable(message)}"[:200])
        self.stream.flush()
        self._drawn = True

    def close(self) -> None:
        """Clear the bar's line (nothing when it never drew)."""
        if self._drawn:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self._drawn = False

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def progress_for(enabled: bool, label: str = "") -> Progress | None:
    """A :class:`Progress` when ``enabled`` and stderr is a TTY, else None (nothing to call)."""
    p = Progress(label, enabled=None if enabled else False)
    return p if p.enabled else None
