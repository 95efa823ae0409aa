"""Ctrl-C and SIGTERM: the first one stops whatever runs, cleanly.

While :func:`catching` is active (the CLI wraps every command in it; the parallel map and the
design multistart use it too), SIGINT raises :class:`KeyboardInterrupt` and SIGTERM raises
:class:`Terminated` (a subclass, so every ``except KeyboardInterrupt`` and ``finally`` cleanup
runs for both: temporary files of :mod:`linearity._util.atomic` and
:mod:`linearity._util.outputs` are removed, worker processes are killed).  The signal is also
*recorded*: CasADi catches the exception raised inside an IPOPT solve and reports the start as
``NonIpopt_Exception_Thrown``, so code that calls a solver in a loop calls :func:`check` after
each solve, and the CLI turns a recorded signal into exit status 130 (SIGINT) or 143 (SIGTERM)
even when a library swallowed it.
See ``docs/parallel.md``.
"""
from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

#: CLI exit status per signal: 128 + the signal number, as shells report it.
EXIT_STATUS: dict[int, int] = {int(signal.SIGINT): 130, int(signal.SIGTERM): 143}


class Terminated(KeyboardInterrupt):
    """Raised by SIGTERM while :func:`catching` is active."""


_received: int | None = None
_depth = 0


def received() -> int | None:
    """The first signal recorded since :func:`reset` (``signal.SIGINT``/``SIGTERM``), or None."""
    return _received


def reset() -> None:
    """Forget a recorded signal (the CLI does this before each command)."""
    global _received
    _received = None


def _exception(signum: int | None) -> KeyboardInterrupt:
    return Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def check() -> None:
    """Raise the recorded interrupt again, if any, inside a :func:`catching` block (outside
    one it does nothing, so a signal recorded long ago never fires later): call it after a
    call that may have swallowed one (an IPOPT solve)."""
    if _received is not None and _depth:
        raise _exception(_received)


_polling = 0


def _handler(signum, frame) -> None:
    global _received
    if _received is None:
        _received = signum
    if not _polling:
        raise _exception(signum)


@contextlib.contextmanager
def polling() -> Iterator[None]:
    """Inside the block a signal is only recorded, not raised: the block calls :func:`check`
    at safe points.  For code that waits on threads and locks (a process pool), where an
    exception raised at an arbitrary point could leave a lock held and hang the exit."""
    global _polling
    _polling += 1
    try:
        yield
    finally:
        _polling -= 1
    check()


@contextlib.contextmanager
def catching() -> Iterator[None]:
    """Install the SIGINT/SIGTERM handlers for the duration of the block (main thread only;
    nested use and other threads are no-ops); the previous handlers are restored.  The
    outermost block starts by forgetting an earlier recorded signal; :func:`received` still
    tells after the block which signal stopped it."""
    global _depth
    if _depth or threading.current_thread() is not threading.main_thread():
        _depth += 1
        try:
            yield
        finally:
            _depth -= 1
        return
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    reset()
    _depth += 1
    try:
        for s in old:
            signal.signal(s, _handler)
        yield
    finally:
        _depth -= 1
        for s, h in old.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Ignore SIGINT/SIGTERM during a short cleanup (killing workers) so that a second
    Ctrl-C cannot cut it short; main thread only, otherwise a no-op."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        for s in old:
            signal.signal(s, signal.SIG_IGN)
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)


def ignore_in_worker() -> None:
    """For worker processes: leave SIGINT to the parent, which cancels and kills the workers
    (otherwise every worker prints its own KeyboardInterrupt traceback)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
