"""Names of the entries of H, C, G in the report's layout (1-based, as printed).

``H12`` is H[0, 1]; ``C2(1,3)`` is the entry of row 2 of C multiplying q̇₁q̇₃; ``G1`` is G[0].
Indices of robots with ten or more joints are separated by commas (``H10,11``).
"""
from __future__ import annotations

from collections.abc import Sequence


def _pair_order(n: int) -> list[tuple[int, int]]:
    return [(i, j) for i in range(n) for j in range(i, n)]


def pair_label(i: int, j: int, n: int) -> str:
    """``"13"`` for the 0-based pair (0, 2) of a robot with n < 10 joints, else ``"1,3"``."""
    return f"{i + 1}{j + 1}" if n < 10 else f"{i + 1},{j + 1}"


def entry_label(kind: str, idx: Sequence[int], n: int) -> str:
    """The label of an entry: ``kind`` ``"H"`` with ``idx = (i, j)``, ``"C"`` with
    ``(row, column)`` (column in the q̇² order (1,1), (1,2), …, (N,N)), ``"G"`` with ``(i,)``.

    >>> entry_label("H", (0, 1), 3), entry_label("C", (1, 2), 3), entry_label("G", (0,), 3)
    ('H12', 'C2(1,3)', 'G1')
    """
    if kind == "H":
        return "H" + pair_label(idx[0], idx[1], n)
    if kind == "C":
        i, j = _pair_order(n)[idx[1]]
        return f"C{idx[0] + 1}({i + 1},{j + 1})"
    if kind == "G":
        return f"G{idx[0] + 1}"
    raise ValueError(f"entry kind must be H, C or G, got {kind!r}")


def entry_labels(n: int, h_upper: bool = False) -> list[tuple[str, tuple[int, ...], str]]:
    """Every entry ``(kind, idx, label)``: H row by row (only i ≤ j with ``h_upper``), then C
    row by row, then G."""
    out: list[tuple[str, tuple[int, ...], str]] = []
    for i in range(n):
        for j in range(i if h_upper else 0, n):
            out.append(("H", (i, j), entry_label("H", (i, j), n)))
    for r in range(n):
        for c in range(n * (n + 1) // 2):
            out.append(("C", (r, c), entry_label("C", (r, c), n)))
    out += [("G", (i,), entry_label("G", (i,), n)) for i in range(n)]
    return out
