"""Figures of an identification: held-out torques measured vs predicted, parameter errors."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .._util.files import pyplot, save_figure


def plot_parameters(ident, path, title: str | None = None) -> Path:
    """Bar chart of the estimate's error in units of its standard deviation (when the truth is
    known) or of the estimate next to the model's values, with ±σ bars."""
    plt = pyplot()
    est = ident.estimate
    x = np.arange(len(est.names))
    fig, ax = plt.subplots(figsize=(max(6, 0.5 * len(x) + 2), 3.6))
    if ident.reference_is_truth:
        z = np.clip(np.nan_to_num(ident.z, nan=0.0, posinf=50, neginf=-50), -50, 50)
        ax.bar(x, z, color=["tab:red" if abs(v) > 3 else "tab:blue" for v in z])
        ax.axhspan(-3, 3, color="0.9", zorder=0)
        ax.set_ylabel("(estimate − true) / σ")
    else:
        ax.errorbar(x, est.beta, yerr=est.std, fmt="o", label="estimate ± σ")
        ax.plot(x, ident.reference_beta, "x", label="model")
        ax.legend()
        ax.set_ylabel("SI units")
    ax.set_xticks(x, est.names, rotation=60)
    ax.set_title(title or f"{ident.robot}: base parameters (cond {est.cond:.3g})")
    return save_figure(fig, path)


def plot_torques(robot, data_test, ident, path, title: str | None = None) -> Path:
    """Held-out torques: measured, predicted by the estimate (and the consistent one)."""
    from .regressor import build_regression
    from .solve import predict
    plt = pyplot()
    reg = build_regression(robot, data_test.q, data_test.v, data_test.a, data_test.tau, ident.bp,
                           terms=getattr(ident, "terms", ()), check=False, keep_all=True,
                           sign_v=data_test.sign_v)
    pred = predict(reg, ident.estimate.beta)
    n = robot.n
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for k in range(n):
        ax = axes[k, 0]
        ax.plot(data_test.t, data_test.tau[:, k], color="0.6", lw=0.8, label="measured")
        ax.plot(data_test.t, pred[:, k], color="tab:blue", lw=1.2, label="predicted (LS)")
        if ident.consistent is not None:
            ax.plot(data_test.t, predict(reg, ident.consistent.beta)[:, k], "--", color="tab:green",
                    lw=1.0, label="predicted (consistent)")
        ax.set_ylabel(f"τ{k + 1} (N·m)")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle(title or f"{ident.robot}: held-out torques")
    return save_figure(fig, path)
