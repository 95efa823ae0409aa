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


def matrix_text(name: str, m: Any, fmt: str = "{:12.6g}") -> str:
    """``name =`` followed by the rows of ``m`` (a vector is printed as one row)."""
    m = np.atleast_2d(np.asarray(m, dtype=float))
    rows = [" ".join(fmt.format(v) for v in r) for r in m]
    return f"{name} =\n" + "\n".join("  " + r for r in rows)
