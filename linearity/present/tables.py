"""Plain fixed-width text tables and matrices (numbers right-aligned, text left-aligned)."""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


def _cell(v: Any, floatfmt: str) -> str:
    if isinstance(v, (float, np.floating)):
        return floatfmt.format(float(v))
    return str(v)


def _numeric(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def table(headers: Sequence[str], rows: Sequence[Sequence[Any]], floatfmt: str = "{:.6g}") -> str:
    """A plain fixed-width table: a header line, a rule, one line per row.

    >>> print(table(["link", "mass (kg)"], [["link1", 2.5], ["link2", 10.0]]))
    link   mass (kg)
    -----  ---------
    link1        2.5
    link2         10
    """
    cells = [[_cell(v, floatfmt) for v in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(headers)]
    out = ["  ".join(h.ljust(w) for h, w in zip(headers, widths)).rstrip(),
           "  ".join("-" * w for w in widths)]
    out += ["  ".join(c.rjust(w) if _numeric(c) else c.ljust(w) for c, w in zip(r, widths)).rstrip()
            for r in cells]
    return "\n".join(out)


#: Relative size below which a printed entry is rounding noise and shows as 0 (docs/cli.md):
#: an entry below 1e-9 of the largest magnitude of its table or matrix.  JSON keeps every digit.
DISPLAY_ZERO = 1e-9


def display_zeros(m: Any, rel: float = DISPLAY_ZERO) -> np.ndarray:
    """``m`` with entries below ``rel`` × its largest magnitude set to 0 (for display only)."""
    a = np.array(m, dtype=float)
    finite = a[np.isfinite(a)]
    big = float(np.abs(finite).max()) if finite.size else 0.0
    a[np.abs(a) < rel * big] = 0.0
    return a


def display_zero_map(values: dict[str, float], rel: float = DISPLAY_ZERO) -> dict[str, float]:
    """``values`` (one quantity, e.g. the parts of an index) with those below ``rel`` × the
    largest magnitude set to 0, for display."""
    shown = display_zeros(list(values.values()), rel).tolist() if values else []
    return dict(zip(values, (float(v) for v in shown)))


def matrix_text(name: str, m: Any, fmt: str = "{:12.6g}") -> str:
    """``name =`` followed by the rows of ``m`` (a vector is printed as one row).  Entries
    below :data:`DISPLAY_ZERO` of the largest entry print as 0 (rounding noise, not a value)."""
    m = display_zeros(np.atleast_2d(np.asarray(m, dtype=float)))
    rows = [" ".join(fmt.format(v) for v in r) for r in m]
    return f"{name} =\n" + "\n".join("  " + r for r in rows)
