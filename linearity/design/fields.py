"""The parsing primitives of the design file: numbers, vectors, intervals, link references and
the key checks, each a one-line :class:`DesignSpecError` naming the file and the key.

Shared by the parser (:mod:`.spec`) and the tables it delegates (:mod:`.robust`'s payload and
tolerance tables), so that neither imports the other for them.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from .._util.errors import UserError
from .._util.numbers import parse_number


class DesignSpecError(UserError):
    """A design specification is malformed; the message names the key."""


def _err(src: str, key: str, msg: str) -> DesignSpecError:
    return DesignSpecError(f"{src}: {key}: {msg}")


def _num(v: Any, src: str, key: str) -> float:
    if isinstance(v, bool):
        raise _err(src, key, f"expected a number, got {v!r}")
    if isinstance(v, (int, float)):
        try:
            x = float(v)
        except OverflowError:  # an integer of hundreds of digits
            raise _err(src, key, f"{str(v)[:20]}… is out of range (beyond ±1.8e308)") from None
    elif isinstance(v, str):
        try:
            x = parse_number(v, key)
        except UserError:
            raise _err(src, key, f"'{v[:40]}' is not a number (numbers and expressions in pi are allowed)") \
                from None
    else:
        raise _err(src, key, f"expected a number, got {type(v).__name__}")
    if not math.isfinite(x):
        raise _err(src, key, "must be finite")
    return x


def _vec(v: Any, n: int, src: str, key: str) -> tuple[float, ...]:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise _err(src, key, f"expected a list of {n} numbers, got {v!r}")
    return tuple(_num(x, src, f"{key}[{i}]") for i, x in enumerate(v))


def _vec3(v: Any, src: str, key: str) -> tuple[float, float, float]:
    """A list of 3 numbers (a point, a direction or box edges)."""
    x, y, z = _vec(v, 3, src, key)
    return (x, y, z)


def _interval(v: Any, src: str, key: str, nonneg: bool = False) -> tuple[float, float]:
    """A number (fixed) or ``[lower, upper]``."""
    if isinstance(v, (list, tuple)):
        lo, hi = _vec(v, 2, src, key)
    else:
        lo = hi = _num(v, src, key)
    if lo > hi:
        raise _err(src, key, f"lower bound {lo:g} exceeds upper bound {hi:g}; swap or relax them")
    if nonneg and lo < 0:
        raise _err(src, key, f"lower bound {lo:g} is negative; a mass must be ≥ 0")
    return lo, hi


def _check_keys(d: dict, allowed: Sequence[str], src: str, key: str) -> None:
    if not isinstance(d, dict):
        raise _err(src, key, f"expected a table, got {type(d).__name__}")
    for k in d:
        if k not in allowed:
            raise _err(src, f"{key}.{k}" if key else k,
                       f"unknown key; allowed here: {', '.join(allowed)}")


def _link_ref(v: Any, src: str, key: str) -> int | str:
    if isinstance(v, bool) or not isinstance(v, (int, str)):
        raise _err(src, key, "expected a joint number (1-based) or a link/joint name")
    if isinstance(v, int) and v < 1:
        raise _err(src, key, f"joint numbers start at 1, got {v}")
    return v
