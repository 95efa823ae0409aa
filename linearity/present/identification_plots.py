"""Figures of an identification: held-out torques measured vs predicted, parameter errors."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .figures import pyplot, save_figure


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
    return plot_validation(robot, data_test, ident, path,
                           title or f"{ident.robot}: held-out torques")


def plot_validation(robot, data, ident, path, title: str | None = None) -> Path:
    """One experiment (rates complete): per joint, measured and predicted torques (left) and
    the residual measured − predicted (right), every sample, for the LS and consistent
    estimates (:func:`.validation.predict`, deadband rule included)."""
    from ..identification.validation import predict
    plt = pyplot()
    preds = {"LS": predict(robot, data, ident.bp, ident.terms, ident.estimate.beta, ident.shape,
                           ident.known_pi)}
    if ident.consistent is not None:
        preds["consistent"] = predict(robot, data, ident.bp, ident.terms, ident.consistent.beta,
                                      ident.shape, ident.known_pi)
    n = robot.n
    fig, axes = plt.subplots(n, 2, figsize=(11, 1.9 * n + 0.6), sharex=True, squeeze=False)
    styles = {"LS": ("tab:blue", "-"), "consistent": ("tab:green", "--")}
    for k in range(n):
        ax, ar = axes[k, 0], axes[k, 1]
        ax.plot(data.t, data.tau[:, k], color="0.6", lw=0.8, label="measured")
        for name, p in preds.items():
            c, ls = styles[name]
            ax.plot(data.t, p[:, k], ls, color=c, lw=1.0, label=f"predicted ({name})")
            ar.plot(data.t, data.tau[:, k] - p[:, k], ls, color=c, lw=0.8, label=name)
        ax.set_ylabel(f"τ{k + 1} (N·m)")
        ar.set_ylabel(f"residual {k + 1} (N·m)")
        ar.axhline(0.0, color="0.3", lw=0.5)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("t (s)")
    fig.suptitle(title or f"{ident.robot}: {data.source or 'validation'}, measured vs predicted")
    return save_figure(fig, path)
