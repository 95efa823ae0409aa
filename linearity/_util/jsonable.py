"""Conversion to JSON-ready Python: numpy arrays and scalars, tuples, result objects."""
from __future__ import annotations

import json
import math
from typing import Any

import numpy as np


def jsonable(x: Any) -> Any:
    """numpy → plain Python, non-finite floats → ``None``, objects with ``to_dict`` → their dict.

    >>> jsonable({"q": np.array([0.5, np.inf]), "n": np.int64(3), (1, 2): True})
    {'q': [0.5, None], 'n': 3, '(1, 2)': True}
    """
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, np.integer):
        return int(x)
    to_dict = getattr(x, "to_dict", None)
    if callable(to_dict) and not isinstance(x, type):
        return jsonable(to_dict())
    return x


def dumps(data: Any, indent: int | None = 2) -> str:
    """``json.dumps`` of :func:`jsonable` ``(data)`` (strict JSON: no NaN or Infinity)."""
    return json.dumps(jsonable(data), indent=indent, allow_nan=False)
