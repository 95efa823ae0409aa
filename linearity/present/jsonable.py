"""JSON-ready conversion; it lives in :mod:`linearity._util.jsonable` (every layer uses it)."""
from __future__ import annotations

from .._util.jsonable import dumps, jsonable

__all__ = ["dumps", "jsonable"]
