"""The one writer of numeric CSV text: a header row and a float table, comma-separated, one
line per row ("\\n"), each number by ``fmt`` (default ``repr``: the shortest text that reads
back to the same float)."""
from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np


def numeric_csv(names: Sequence[str], table: np.ndarray, fmt: Callable[[float], str] = repr) -> str:
    """``names`` as the header, then the rows of ``table`` ((rows, len(names)) floats)."""
    arr = np.asarray(table, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != len(names):
        raise ValueError(f"a table of {len(names)} columns expected, got shape {arr.shape}")
    lines = [",".join(names)] + [",".join(fmt(float(x)) for x in row) for row in arr]
    return "\n".join(lines) + "\n"
