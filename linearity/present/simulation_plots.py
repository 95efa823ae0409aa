"""Figures of the simulation study (matplotlib, Agg backend, written to files).

* :func:`plot_response`: joint positions, rates and accelerations against time, one panel
  row each (report Fig. 3.4 a–c); revolute joints in degrees, prismatic in metres.
* :func:`plot_pi_le`: performance index against Linearity Index (report Fig. 3.5).
"""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from .figures import pyplot as _plt
from .figures import save_figure


def _save(fig, path) -> Path:
    return save_figure(fig, path, dpi=120)


def plot_response(result, path, title: str | None = None, limits: tuple[ArrayLike, ArrayLike] | None = None
                  ) -> Path:
    """Positions, rates and accelerations vs time (Fig. 3.4 a–c) to ``path`` (png/pdf/svg).
    ``limits``: ``(lower, upper)`` joint limits (rad or m), drawn as dashed lines on the
    position panel in each joint's colour (infinite ones are left out)."""
    plt = _plt()
    fine = result.t_final / 1000.0
    if getattr(result, "sampler", None) is not None and result.t.size > 1 and result.t[1] - result.t[0] > fine:
        result = result.resample(fine)   # smooth curves from the dense output
    rev = np.array([t == "revolute" for t in result.joint_types])
    scale = np.where(rev, 180.0 / np.pi, 1.0)
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 8.5), sharex=True)
    labels = (("position", "°", "m"), ("rate", "°/s", "m/s"), ("acceleration", "°/s²", "m/s²"))
    for ax, arr, (what, ur, up) in zip(axes, (result.q, result.v, result.a), labels):
        for k in range(arr.shape[1]):
            ax.plot(result.t, arr[:, k] * scale[k], label=f"joint {k + 1}")
        if what == "position":
            for k in range(arr.shape[1]):
                ax.plot(result.t, result.q_des[:, k] * scale[k], ls=":", color=f"C{k}", lw=1)
            if limits is not None:
                _draw_limits(ax, limits, scale)
        unit = ur if rev.all() else (up if not rev.any() else f"{ur} or {up}")
        ax.set_ylabel(f"{what} ({unit})")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(title or f"{result.robot}: {result.controller.get('controller', '')}, "
                      f"PI = {result.PI:.4g}")
    return _save(fig, path)


def _draw_limits(ax, limits, scale: np.ndarray) -> None:
    """Dashed lines at each joint's finite lower and upper limit; the y range shows the data
    and the limits within one data range of it (a joint limit at ±360° does not flatten a
    10° motion)."""
    lo, hi = (np.asarray(v, float) * scale for v in limits)
    y0, y1 = ax.get_ylim()
    span = y1 - y0
    near = [v for v in np.concatenate([lo, hi]) if np.isfinite(v) and y0 - span <= v <= y1 + span]
    for k in range(lo.size):
        for v in (lo[k], hi[k]):
            if np.isfinite(v):
                ax.axhline(v, ls="--", lw=0.8, color=f"C{k}", alpha=0.6)
    ax.set_ylim(min([y0, *near]) - 0.03 * span, max([y1, *near]) + 0.03 * span)
    ax.plot([], [], ls="--", lw=0.8, color="0.4", label="joint limits")


def plot_pi_le(le: ArrayLike, pi: ArrayLike, path, labels: Sequence | None = None,
               title: str | None = None, xlabel: str = "LE", ylabel: str = "PI (rad²·s)") -> Path:
    """PI against LE (Fig. 3.5), points joined in sweep order and optionally labelled."""
    plt = _plt()
    le = np.asarray(le, dtype=float)
    pi = np.asarray(pi, dtype=float)
    ok = np.isfinite(le) & np.isfinite(pi)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.plot(le[ok], pi[ok], "o-", ms=4)
    if labels is not None:
        for x, y, lab, good in zip(le, pi, labels, ok):
            if good:
                ax.annotate(str(lab), (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title)
    return _save(fig, path)
