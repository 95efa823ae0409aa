"""Files from a simulation: the sampled CSV (like the report's ``OUT.DYN``) and a JSON summary.

Both are written completely or not at all (temporary file in the same folder, then
``os.replace``).
"""
from __future__ import annotations

import csv
import io
import os
from pathlib import Path

from .._util.files import atomic_write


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
    """The sampled run as CSV text (SI: rad, rad/s, rad/s², N·m; m, m/s, N for prismatic)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(csv_columns(result))
    for r in range(result.t.size):
        row = [result.t[r]]
        for arr in (result.q, result.v, result.a, result.q_des, result.e, result.e_dot, result.tau):
            row += list(arr[r])
        w.writerow([f"{x:.10g}" for x in row])
    return buf.getvalue()


def write_csv(result, path: str | os.PathLike) -> Path:
    """Write :func:`csv_text` to ``path``."""
    return atomic_write(path, csv_text(result))
