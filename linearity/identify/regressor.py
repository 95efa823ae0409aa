"""The stacked observation matrix of inertial-parameter identification (report eq. 4.13–4.14).

The report (ch. 4, after Atkeson, An & Hollerbach 1986) writes the Newton–Euler equations
linear in the 10 parameters of each link, ``w_kk = A_k Φ_k`` (eq. 4.7), propagates them to
every joint (eq. 4.12–4.13) and keeps only the joint-axis components, ``τ = K Ψ`` (eq. 4.14).
Here the same joint-axis rows come from :func:`linearity.baseparams.report_regressor`
(``τ = Y(q, q̇, q̈) π``, π in report order), stacked over the M samples:

    y = [τ(t_1); …; τ(t_M)]  (M·N),     W = [Y(t_1); …; Y(t_M)]  (M·N × 10N),

rows ordered sample by sample (joint 1 … N of sample 1, then sample 2, …).

``W`` itself is rank deficient for every data set (parameters that never appear, and those
that only act in groups, report eq. 2.18–2.19), so the problem is reduced to the base
parameters ``β = K π`` of :func:`linearity.baseparams.base_parameters`: ``W π = W_B β`` with
``W_B = W[:, base_index]``.  ``W_B`` has full column rank when the trajectory excites the
robot enough; how well is measured by its condition number.

Springs (``robot.springs``) are known, not identified: their joint torques ``∂U_spring/∂q`` are
subtracted from the measured torques, ``y = τ − ∂U_spring/∂q``.

Weighting: each joint's rows may be divided by that joint's torque-noise standard deviation
``σ_k`` (N·m) so that all rows have unit variance (weighted least squares, Gautier 1997).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..baseparams import BaseParameters, base_parameters, report_regressor
from ..errors import UserError


@dataclass
class Regression:
    """A stacked identification problem ``y ≈ W_B β`` (optionally row-weighted).

    Attributes
    ----------
    W_full: (M·N, 10N) regressor in the report's parameter order (unweighted).
    W: (M·N, r) base regressor ``W_full[:, bp.base_index]`` (unweighted).
    y: (M·N,) measured joint torques (N·m or N), stacked like the rows.
    joint: (M·N,) 0-based joint index of every row.
    weights: (N,) row weight per joint (1/σ_k), ones when unweighted.
    bp: the base-parameter set.
    n_samples: M.
    """

    W_full: np.ndarray
    W: np.ndarray
    y: np.ndarray
    joint: np.ndarray
    weights: np.ndarray
    bp: BaseParameters
    n_samples: int

    @property
    def n_joints(self) -> int:
        return int(self.weights.size)

    def weighted(self) -> tuple[np.ndarray, np.ndarray]:
        """``(diag(w) W_B, diag(w) y)`` with the per-row weights of :attr:`weights`."""
        w = self.weights[self.joint]
        return self.W * w[:, None], self.y * w

    def with_weights(self, weights) -> "Regression":
        """The same problem with per-joint weights ``weights`` (N positive numbers)."""
        w = check_weights(weights, self.n_joints)
        return Regression(self.W_full, self.W, self.y, self.joint, w, self.bp, self.n_samples)

    def subset(self, samples: np.ndarray) -> "Regression":
        """The rows of the given 0-based sample indices."""
        samples = np.asarray(samples, dtype=int)
        n = self.n_joints
        rows = (samples[:, None] * n + np.arange(n)[None, :]).reshape(-1)
        return Regression(self.W_full[rows], self.W[rows], self.y[rows], self.joint[rows],
                          self.weights, self.bp, int(samples.size))


def check_weights(weights, n: int) -> np.ndarray:
    w = np.asarray(weights, dtype=float).reshape(-1)
    if w.size == 1:
        w = np.full(n, float(w[0]))
    if w.size != n or not np.isfinite(w).all() or (w <= 0).any():
        raise UserError(f"joint weights must be {n} positive finite numbers, got {w.tolist()}")
    return w


def stacked_regressor(robot, Q: np.ndarray, V: np.ndarray, A: np.ndarray) -> np.ndarray:
    """``W`` (M·N × 10N), rows sample by sample, from (M, N) arrays of q, q̇, q̈ (SI)."""
    Q, V, A = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (Q, V, A))
    n = robot.n
    if not (Q.shape == V.shape == A.shape) or Q.shape[1] != n:
        raise UserError(f"q, q̇, q̈ must be (M, {n}) arrays of the same shape, got "
                        f"{Q.shape}, {V.shape}, {A.shape}")
    model = robot.model
    data = model.createData()
    out = np.empty((Q.shape[0] * n, 10 * n))
    for k in range(Q.shape[0]):
        out[k * n:(k + 1) * n] = report_regressor(robot, Q[k], V[k], A[k], model, data)
    return out


def base_regressor(robot, Q, V, A, bp: BaseParameters | None = None) -> np.ndarray:
    """``W_B`` (M·N × r): the stacked regressor's base columns (``bp`` default: computed)."""
    bp = base_parameters(robot) if bp is None else bp
    return stacked_regressor(robot, Q, V, A)[:, bp.base_index]


def build_regression(robot, Q, V, A, TAU, bp: BaseParameters | None = None,
                     weights=None) -> Regression:
    """The identification problem from samples (rows of ``Q, V, A, TAU``: (M, N), SI units).

    ``bp``: base parameters (default :func:`base_parameters(robot)`); ``weights``: per-joint
    row weights (e.g. ``1/σ_k``), default 1."""
    bp = base_parameters(robot) if bp is None else bp
    TAU = np.atleast_2d(np.asarray(TAU, dtype=float))
    Wf = stacked_regressor(robot, Q, V, A)
    m, n = TAU.shape[0], robot.n
    if TAU.shape != (Wf.shape[0] // n, n):
        raise UserError(f"torques must be an ({Wf.shape[0] // n}, {n}) array, got {TAU.shape}")
    if not (np.isfinite(Wf).all() and np.isfinite(TAU).all()):
        raise UserError("the data contain non-finite values (NaN or inf)")
    springs = list(getattr(robot, "springs", None) or [])
    if springs:  # known spring torques are not identified: τ − ∂U_spring/∂q = Y π
        from ..springs import spring_force
        Q2 = np.atleast_2d(np.asarray(Q, dtype=float))
        TAU = TAU - np.array([spring_force(robot, springs, qk) for qk in Q2])
    w = np.ones(n) if weights is None else check_weights(weights, n)
    return Regression(W_full=Wf, W=Wf[:, bp.base_index], y=TAU.reshape(-1),
                      joint=np.tile(np.arange(n), m), weights=w, bp=bp, n_samples=m)


def condition_number(W: np.ndarray, scaled: bool = False) -> float:
    """2-norm condition number ``σ_max/σ_min`` of ``W`` (inf when rank deficient).

    ``scaled``: of the column-normalised matrix (unit-independent; the plain one depends on
    the units of the parameters, here SI)."""
    W = np.asarray(W, dtype=float)
    if scaled:
        nrm = np.linalg.norm(W, axis=0)
        nrm[nrm == 0] = 1.0
        W = W / nrm
    s = np.linalg.svd(W, compute_uv=False)
    if s.size == 0 or s[-1] <= s[0] * 1e-300 or s[-1] == 0:
        return float("inf")
    return float(s[0] / s[-1])
