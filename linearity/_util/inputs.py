"""The input kit: values that people give per joint, checked one way with one message style.

:func:`per_joint` turns "one number or one per joint" (an option's list, a TOML array, an API
argument) into an ``(n,)`` array, or raises the caller's error with a line that names the
option or key (``what``), what it needs and what it got.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .errors import UserError


def per_joint(values, n: int, what: str, *, lower: float | None = None, strict: bool = False,
              error: Callable[[str], Exception] = UserError) -> np.ndarray:
    """``values`` (a number or ``n`` of them) as ``n`` finite floats, one per joint; with
    ``lower``, each ``≥ lower`` (``> lower`` when ``strict``).  ``error(message)`` otherwise."""
    try:
        arr = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise error(f"{what} needs one number or {n} (one per joint), got {values!r}") from None
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n:
        raise error(f"{what} needs one number or {n} (one per joint), got {arr.size}")
    if not np.isfinite(arr).all():
        raise error(f"{what} must be finite, got {arr.tolist()}")
    if lower is not None:
        bad = arr <= lower if strict else arr < lower
        if bad.any():
            k = int(np.argmax(bad))
            raise error(f"{what} must be {'>' if strict else '>='} {lower:g}, got {arr[k]:g} for joint {k + 1}")
    return arr
