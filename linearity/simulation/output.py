"""Files from a simulation: the sampled CSV (like the report's ``OUT.DYN``) and a JSON summary.

Both are written completely or not at all (temporary file in the same folder, then
``os.replace``).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._util.atomic import atomic_write
from .._util.csvtext import numeric_csv


def csv_columns(result) -> list[str]:
    """Column names in the joint-data dialect that ``identify --data`` reads (docs/data.md):
    ``t`` (s), then per joint ``q``, ``dq`` (rate), ``ddq``, ``q_des``, ``e``, ``e_dot``,
    ``tau``, suffixed with the 1-based joint number."""
    n = len(result.joint_names)
    cols = ["t"]
    for base in ("q", "dq", "ddq", "q_des", "e", "e_dot", "tau"):
        cols += [f"{base}{k + 1}" for k in range(n)]
    return cols


def csv_text(result) -> str:
    """The sampled run as CSV text (SI: rad, rad/s, rad/s², N·m; m, m/s, N for prismatic), ten
    significant digits."""
    table = np.hstack([np.asarray(result.t, float).reshape(-1, 1)]
                      + [np.asarray(a, float) for a in (result.q, result.v, result.a, result.q_des, result.e,
                                                         result.e_dot, result.tau)])
    return numeric_csv(csv_columns(result), table, fmt=lambda x: f"{x:.10g}")


def write_csv(result, path: str | os.PathLike) -> Path:
    """Write :func:`csv_text` to ``path``."""
    return atomic_write(path, csv_text(result))
