"""Figures of a design: LE contributions before/after and parameters before/after."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .figures import figure, save_figure


def _save(fig, path: Path, label_chars: int | None = None) -> Path:
    """Save at 120 dpi; with ``label_chars`` (the longest rotated tick label) the margins are
    set from it and the figure is drawn once (``bbox_inches="tight"``, used otherwise, draws
    it twice)."""
    if label_chars is None:
        return save_figure(fig, path, dpi=120)
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=0.7 / w, right=1 - 0.2 / w, top=1 - 0.35 / h,
                        bottom=min(0.6, (0.25 + 0.075 * label_chars) / h))
    return save_figure(fig, path, dpi=120, tight=False)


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
    labels, bv, av = contribution_entries(rep)
    big = max(np.abs(bv).max(), 1e-300)     # torque-index shares may be negative (cross terms)
    keep = (np.abs(bv) > 1e-6 * big) | (np.abs(av) > 1e-6 * big)
    idx = np.nonzero(keep)[0]
    fig = figure((max(6, 0.28 * len(idx)), 3.8))
    ax = fig.subplots()
    x = np.arange(len(idx))
    key, name = ("LE_tau", "LE_τ") if rep.get("measure") == "torque" else ("LE", "LE")
    ax.bar(x - 0.2, bv[idx], 0.4, label=f"before ({name} {rep[key + '_before']:.4g})")
    ax.bar(x + 0.2, av[idx], 0.4, label=f"after ({name} {rep[key + '_after']:.4g})")
    ax.set_xticks(x)
    ax.set_xticklabels([labels[k] for k in idx], rotation=90, fontsize=7)
    ax.set_ylabel("share of LE_τ (N²·m²)" if key == "LE_tau" else "contribution to LE")
    ax.set_title(f"{rep['model']} — {rep['design']}: {name} contributions")
    ax.legend()
    return _save(fig, Path(path), max(len(labels[k]) for k in idx))


def parameters_plot(rep: dict, path: Path) -> Path | None:
    """Before/after values of the parameters that changed (SI units)."""
    from ..design.report import changed_parameters
    ch = changed_parameters(rep["parameters"])
    if not ch:
        return None
    fig = figure((max(6, 0.35 * len(ch)), 3.8))
    ax = fig.subplots()
    x = np.arange(len(ch))
    ax.bar(x - 0.2, [p["before"] for p in ch], 0.4, label="before")
    ax.bar(x + 0.2, [p["after"] for p in ch], 0.4, label="after")
    ax.set_xticks(x)
    ax.set_xticklabels([p["name"] for p in ch], rotation=90, fontsize=8)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_ylabel("value (SI: kg·m², kg·m, kg)")
    ax.set_title(f"{rep['model']} — {rep['design']}: parameters that changed")
    ax.legend()
    return _save(fig, Path(path), max(len(p["name"]) for p in ch))


#: the design figures, in order: (function of the report and the path, file name)
FIGURES = ((contributions_plot, "contributions.png"), (parameters_plot, "parameters.png"))
