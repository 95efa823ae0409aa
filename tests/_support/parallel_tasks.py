"""Module-level task functions for the parallel-map tests (worker processes import them by
name: pytest's pythonpath puts tests/ on sys.path, and workers inherit it)."""
from __future__ import annotations

import os
import signal
import time

from linearity._util.errors import UserError


def square(x: float) -> float:
    return x * x


def affine(shared: tuple[float, float], x: float) -> tuple[int, float]:
    a, b = shared
    return os.getpid(), a * x + b


def fail_from(limit: int, x: int) -> int:
    """Fails for every x ≥ limit (the serial loop raises at x = limit)."""
    if x >= limit:
        time.sleep(0.01 * (10 - x) if x < 10 else 0)   # later failures tend to finish first
        raise UserError(f"task {x} failed")
    return x


def swallow_sigint(_: int) -> int:
    """Like an IPOPT solve under CasADi: an interrupt arrives and is swallowed."""
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    return 1


def timed_sleep(seconds: float, x: int) -> tuple[int, float, float]:
    """Sleeps ``seconds``; (pid, start, end) on the system's monotonic clock."""
    t0 = time.monotonic()
    time.sleep(seconds)
    return os.getpid(), t0, time.monotonic()
