"""The input kit: values that people give per joint, checked one way with one message style.

:func:`per_joint` turns "one number or one per joint" (an option's list, a TOML array, an API
argument) into an ``(n,)`` array, or raises the caller's error with a line that names the
option or key (``what``), what it needs and what it got.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .errors import UserError


def per_joint(values, n: int, what: str, *, lower: float | None = None, strict: bool = False,
              error: Callable[[str], Exception] = UserError, names: Sequence[str] | None = None,
              units: Sequence[str] | None = None) -> np.ndarray:
    """``values`` (a number or ``n`` of them) as ``n`` finite floats, one per joint; with
    ``lower``, each ``≥ lower`` (``> lower`` when ``strict``).  ``error(message)`` otherwise,
    naming the joint (with its name from ``names`` and its unit from ``units`` when given)."""
    try:
        arr = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise error(f"{what} needs one number or {n} (one per joint), got {values!r}") from None
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n:
        raise error(f"{what} needs one number or {n} (one per joint), got {arr.size}")

    def joint(k: int) -> str:
        extra = ", ".join(x for x in ((names[k] if names else ""), (units[k] if units else "")) if x)
        return f"joint {k + 1}" + (f" ({extra})" if extra else "")
    if not np.isfinite(arr).all():
        k = int(np.argmax(~np.isfinite(arr)))
        raise error(f"{what} must be finite, got {arr[k]:g} for {joint(k)}")
    if lower is not None:
        bad = arr <= lower if strict else arr < lower
        if bad.any():
            k = int(np.argmax(bad))
            raise error(f"{what} must be {'>' if strict else '>='} {lower:g}, got {arr[k]:g} for {joint(k)}")
    return arr


def parse_table(text: str, source: str, what: str, *, json_format: bool = False,
                error: Callable[[str], Exception] = UserError) -> Any:
    """The parsed TOML (a dict) or JSON ``text`` read from ``source``; ``error(message)``
    naming ``what`` and ``source`` for text that is not one, or nested too deeply."""
    import json
    import tomllib
    kind = "JSON" if json_format else "TOML"
    try:
        data = json.loads(text) if json_format else tomllib.loads(text)
    except RecursionError:
        raise error(f"{what} {source} is nested too deeply") from None
    except ValueError as e:                 # TOMLDecodeError and JSONDecodeError are ValueErrors
        raise error(f"{what} {source} is not valid {kind}: {e}") from None
    return data


def read_table(path, what: str, *, json_format: bool | None = None,
               error: Callable[[str], Exception] = UserError) -> Any:
    """The TOML (or JSON: ``json_format``, default for a ``.json`` name) file at ``path`` as a dict: read as an input
    of the run (:func:`linearity._util.reading.read_input_text`: regular files, size and nesting
    caps), every problem one ``error(message)`` naming ``what`` and the file."""
    from pathlib import Path

    from .reading import read_input_text
    p = Path(path)
    try:
        text = read_input_text(p, what)
    except UserError as e:
        raise (e if error is UserError else error(str(e))) from None
    if json_format is None:
        json_format = p.suffix.lower() == ".json"
    return parse_table(text, str(p), what, json_format=json_format, error=error)


def check_keys(table: dict, allowed, where: str, *, error: Callable[[str], Exception] = UserError) -> None:
    """Every key of ``table`` is in ``allowed``; else ``error`` with the one message style
    ``WHERE: unknown key 'K'; allowed: A, B, C`` (the first unknown key, in the table's order)."""
    allowed = tuple(allowed)
    for key in table:
        if key not in allowed:
            raise error(f"{where}: unknown key {str(key)!r}; allowed: {', '.join(allowed)}")
