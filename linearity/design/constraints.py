"""A row of a design problem: a named constraint and the hint that says what to relax."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Constraint:
    """A named constraint ``lb ≤ g ≤ ub`` and what to relax if it blocks."""

    name: str
    lb: float
    ub: float
    hint: str
    kind: str = "linear"     # "linear", "psd", "mass", "spring", "geometry" or "length"
    link: int | None = None  # 0-based link for "psd" rows
