"""Torque prediction on a further experiment, and the figures that say whether a model holds.

Every sample counts: the prediction is made for every (filtered) sample of the experiment,
joints at rest included.  Friction at rest is whatever the friction law gives there (0 for
``sign`` and ``tanh`` at q̇ = 0) unless the ``deadband`` rule is on
(:class:`.regressor.FrictionShape`): then, for joint k with ``|q̇_k| < v_db``, the friction
takes the value the static torque balance needs within ``±Fs_k`` (``Fs = Fc + Fst``, the
static level), i.e. the predicted torque is

    τ̂_k = τ_nf,k + clip(τ_k − τ_nf,k, −Fs_k, Fs_k),

``τ_nf`` the prediction without the Coulomb and Stribeck terms.  Stiction is set-valued: a
joint at rest can hold any torque inside the band, and the error counted is the distance of
the measured torque from that band.

Figures per joint (:func:`metrics`), measured ``τ`` against predicted ``τ̂`` over M samples:

* RMS error ``sqrt(mean (τ − τ̂)²)`` (N·m);
* NRMSE = RMS error / RMS measured torque ``sqrt(mean τ²)`` (a fraction);
* R² = 1 − Σ(τ − τ̂)² / Σ(τ − mean τ)²;
* the largest absolute error ``max |τ − τ̂|`` (N·m).
"""
from __future__ import annotations

import numpy as np

from .regressor import FrictionShape, build_regression, coulomb_column, stribeck_column


def metrics(measured: np.ndarray, predicted: np.ndarray) -> dict:
    """Per-joint ``{samples, rms, nrmse, r2, max_abs}`` (module docstring) of (M, N) arrays."""
    tau = np.atleast_2d(np.asarray(measured, float))
    e = tau - np.atleast_2d(np.asarray(predicted, float))
    rms = np.sqrt(np.mean(e ** 2, axis=0))
    ref = np.sqrt(np.mean(tau ** 2, axis=0))
    ss_tot = np.sum((tau - tau.mean(axis=0)) ** 2, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        nrmse = np.where(ref > 0, rms / np.where(ref > 0, ref, 1.0), np.where(rms > 0, np.inf, 0.0))
        r2 = np.where(ss_tot > 0, 1.0 - np.sum(e ** 2, axis=0) / np.where(ss_tot > 0, ss_tot, 1.0), 0.0)
    return {"samples": int(tau.shape[0]), "rms": rms.tolist(), "nrmse": nrmse.tolist(),
            "r2": r2.tolist(), "max_abs": np.max(np.abs(e), axis=0).tolist()}


def _coefficient(bp, beta: np.ndarray, name: str) -> float:
    return float(beta[bp.names.index(name)]) if name in bp.names else 0.0


def predict(robot, data, bp, terms, beta: np.ndarray, shape: FrictionShape | None = None,
            known_pi=None, reg=None) -> np.ndarray:
    """Predicted joint torques (M, N) on ``data`` (rates complete) by the base parameters
    ``beta`` of ``bp`` with actuator ``terms``, every sample, the deadband rule applied when
    ``shape.deadband`` is set (module docstring); ``known_pi``: a declared payload's π, whose
    torques are added; ``reg``: the regression of ``data`` when already built."""
    if reg is None:
        reg = build_regression(robot, data.q, data.v, data.a, data.tau, bp, terms=terms, check=False,
                               sign_v=data.sign_v, shape=shape, known_pi=known_pi,
                               column_filter=data.filter_column if data.filtering else None)
    m, n = reg.n_samples, robot.n
    tau = np.atleast_2d(np.asarray(data.tau, float))
    known = tau - reg.y.reshape(m, n)          # springs and a declared payload: known torques
    pred = (reg.W @ beta).reshape(m, n) + known
    if shape is None or shape.deadband is None or not terms:
        return pred
    fc = np.array([_coefficient(bp, beta, f"Fc{k + 1}") for k in range(n)]) if "coulomb" in terms else np.zeros(n)
    fst = (np.array([_coefficient(bp, beta, f"Fst{k + 1}") for k in range(n)])
           if "stribeck" in terms else np.zeros(n))
    cf = data.filter_column if data.filtering else None
    sticky = (fc * coulomb_column(data.v, data.sign_v, shape, cf)
              + fst * stribeck_column(data.v, data.sign_v, shape, cf))
    no_stick = pred - sticky
    fs = np.maximum(fc + fst, 0.0)
    band = no_stick + np.clip(tau - no_stick, -fs, fs)
    rest = np.abs(np.asarray(data.v, float)) < shape.deadband
    return np.where(rest, band, pred)


def validation_report(robot, data, bp, terms, estimates: dict, shape: FrictionShape | None = None,
                      known_pi=None, n_read: int | None = None) -> dict:
    """Figures of each estimate (``{label: beta}``, None skipped) on one experiment:
    ``{file, samples, samples_read, <label>: metrics}``."""
    out: dict = {"file": data.source, "samples": data.n_samples,
                 "samples_read": data.n_samples if n_read is None else int(n_read),
                 "grid": (data.meta.get("resampled") or {}).get("n_out")}
    reg = build_regression(robot, data.q, data.v, data.a, data.tau, bp, terms=terms, check=False,
                           sign_v=data.sign_v, shape=shape, known_pi=known_pi,
                               column_filter=data.filter_column if data.filtering else None)
    for label, beta in estimates.items():
        if beta is None:
            continue
        out[label] = metrics(data.tau, predict(robot, data, bp, terms, beta, shape, known_pi, reg))
        if shape is not None and shape.deadband is not None and terms:
            from dataclasses import replace
            point = predict(robot, data, bp, terms, beta, replace(shape, deadband=None), known_pi, reg)
            out[label]["no_deadband"] = metrics(data.tau, point)
    return out
