"""Figures of a design: LE contributions before/after and parameters before/after."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .._util.files import pyplot as _plt
from .._util.files import save_figure


def _save(fig, path: Path) -> Path:
    return save_figure(fig, path, dpi=120)


def contribution_entries(rep: dict) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Labels and the before/after contributions of every H, C, G entry (report layout)."""
    cb, ca = rep.get("contributions_before") or {}, rep.get("contributions_after") or {}
    if not cb or "G" not in cb:
        return [], np.zeros(0), np.zeros(0)
    n = len(cb["G"])
    pairs = [(i, j) for i in range(n) for j in range(i, n)]
    labels, vb, va = [], [], []
    for i in range(n):
        for j in range(n):
            labels.append(f"H{i + 1}{j + 1}")
            vb.append(cb["H"][i][j])
            va.append(ca["H"][i][j])
    for r in range(n):
        for c, (i, j) in enumerate(pairs):
            labels.append(f"C{r + 1},{i + 1}{j + 1}")
            vb.append(cb["C"][r][c])
            va.append(ca["C"][r][c])
    for i in range(n):
        labels.append(f"G{i + 1}")
        vb.append(cb["G"][i])
        va.append(ca["G"][i])
    return labels, np.asarray(vb, float), np.asarray(va, float)


def contributions_plot(rep: dict, path: Path) -> Path | None:
    """Bar chart of every H, C, G entry's contribution to LE, before and after."""
    if not rep.get("contributions_before"):
        return None
    plt = _plt()
    labels, bv, av = contribution_entries(rep)
    big = max(np.abs(bv).max(), 1e-300)     # torque-index shares may be negative (cross terms)
    keep = (np.abs(bv) > 1e-6 * big) | (np.abs(av) > 1e-6 * big)
    idx = np.nonzero(keep)[0]
    fig, ax = plt.subplots(figsize=(max(6, 0.28 * len(idx)), 3.8))
    x = np.arange(len(idx))
    key, name = ("LE_tau", "LE_τ") if rep.get("measure") == "torque" else ("LE", "LE")
    ax.bar(x - 0.2, bv[idx], 0.4, label=f"before ({name} {rep[key + '_before']:.4g})")
    ax.bar(x + 0.2, av[idx], 0.4, label=f"after ({name} {rep[key + '_after']:.4g})")
    ax.set_xticks(x)
    ax.set_xticklabels([labels[k] for k in idx], rotation=90, fontsize=7)
    ax.set_ylabel("share of LE_τ (N²·m²)" if key == "LE_tau" else "contribution to LE")
    ax.set_title(f"{rep['model']} — {rep['design']}: {name} contributions")
    ax.legend()
    out = _save(fig, Path(path))
    plt.close(fig)
    return out


def parameters_plot(rep: dict, path: Path) -> Path | None:
    """Before/after values of the parameters that changed (SI units)."""
    ch = [p for p in rep["parameters"] if abs(p["after"] - p["before"]) > 1e-12 * max(1, abs(p["before"]))]
    if not ch:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(max(6, 0.35 * len(ch)), 3.8))
    x = np.arange(len(ch))
    ax.bar(x - 0.2, [p["before"] for p in ch], 0.4, label="before")
    ax.bar(x + 0.2, [p["after"] for p in ch], 0.4, label="after")
    ax.set_xticks(x)
    ax.set_xticklabels([p["name"] for p in ch], rotation=90, fontsize=8)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_ylabel("value (SI: kg·m², kg·m, kg)")
    ax.set_title(f"{rep['model']} — {rep['design']}: parameters that changed")
    ax.legend()
    out = _save(fig, Path(path))
    plt.close(fig)
    return out
