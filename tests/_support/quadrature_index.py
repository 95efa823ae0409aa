"""An independent second computation of the Linearity Index's quadratic form, for tests only.

:class:`QuadratureIndex` builds ``Q`` by tensor-product quadrature of Pinocchio's joint-torque
regressor (Gauss–Legendre on each joint range, or the trapezoidal rule on a full turn), with
no use of the package's coefficient tensors or closed-form integrals; the tests compare it
with :class:`linearity.index.le.LinearityIndex`.  It is never used for a result.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from linearity._util.errors import UserError
from linearity._util.pin import pin
from linearity.index.le import C_TARGETS, G_TARGETS, H_TARGETS, check_region
from linearity.model import params as P
from linearity.model.springs import spring_force


def _nodes(lo: float, hi: float, k: int, revolute: bool) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature nodes and weights summing to 1 (the mean over [lo, hi])."""
    if revolute and abs((hi - lo) - 2 * math.pi) < 1e-12:
        x = lo + (hi - lo) * (np.arange(k) + 0.5) / k
        return x, np.full(k, 1.0 / k)
    t, w = np.polynomial.legendre.leggauss(k)
    return lo + (hi - lo) * (t + 1) / 2, w / 2


def _weights(weights: Any, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    nc = n * (n + 1) // 2
    wh, wc, wg = np.ones((n, n)), np.ones((n, nc)), np.ones(n)
    if weights:
        if "H" in weights:
            w = np.asarray(weights["H"], dtype=float)
            wh = np.triu(w) + np.triu(w, 1).T  # the user gives the upper half
        if "C" in weights:
            wc = np.asarray(weights["C"], dtype=float).reshape(n, nc)
        if "G" in weights:
            wg = np.asarray(weights["G"], dtype=float).reshape(n)
    return wh, wc, wg


@dataclass
class _Entry:
    kind: str        # "H", "C" or "G"
    index: tuple
    weight: float
    target: str      # "mean" or "zero"


class QuadratureIndex:
    """LE(π) = πᵀQπ + 2bᵀπ + c by quadrature (same attributes as ``LinearityIndex``).

    ``points`` nodes per joint; the error is below 1e-12 relative for the arms in this
    project with the default 14 (Gauss–Legendre converges exponentially on trigonometric
    polynomials; the trapezoidal rule on a full turn is exact up to degree ``points − 1``).
    Springs (``robot.springs``, zero free length, between any two links of a branch) add the
    π-independent term ``spring_force(q)`` to G, hence ``b`` and ``c``."""

    def __init__(self, robot, region=None, weights=None, h_target="constant", c_target="zero",
                 g_target="constant", gravity=None, points: int = 14):
        if h_target not in H_TARGETS or c_target not in C_TARGETS or g_target not in G_TARGETS:
            raise UserError(f"unknown target: h_target in {H_TARGETS}, c_target in {C_TARGETS}, "
                            f"g_target in {G_TARGETS}")
        n = robot.n
        self.robot = robot
        self.region = check_region(robot, region)
        self.volume = float(np.prod(self.region[:, 1] - self.region[:, 0]))
        wh, wc, wg = _weights(weights, n)
        pairs = [(i, j) for i in range(n) for j in range(i, n)]
        self.pairs = pairs
        g = robot.gravity if gravity is None else np.asarray(gravity, dtype=float)
        model0 = robot.model.copy()
        model0.gravity = pin.Motion(np.zeros(3), np.zeros(3))
        modelg = robot.model.copy()
        modelg.gravity = pin.Motion(np.asarray(g, dtype=float), np.zeros(3))
        d0, dg = model0.createData(), modelg.createData()
        perm = P.permutation_pinocchio_from_report(n)

        def reg(model, data, q, v, a):
            y = pin.computeJointTorqueRegressor(model, data, q, v, a)
            out = np.empty_like(y)
            out[:, perm] = y
            return out

        axes = [_nodes(lo, hi, points, rev) for (lo, hi), rev in zip(self.region, robot.is_revolute)]
        grids = np.meshgrid(*[a[0] for a in axes], indexing="ij")
        wgrid = np.ones_like(grids[0])
        for k, (_, w) in enumerate(axes):
            shape = [1] * n
            shape[k] = -1
            wgrid = wgrid * w.reshape(shape)
        qs = np.stack([g_.ravel() for g_ in grids], axis=1)
        ws = wgrid.ravel()
        z = np.zeros(n)
        eye = np.eye(n)
        nc = len(pairs)
        npar = 10 * n
        A_H = np.empty((len(qs), n, n, npar))
        A_C = np.empty((len(qs), n, nc, npar))
        A_G = np.empty((len(qs), n, npar))
        springs = list(getattr(robot, "springs", None) or [])
        g_sp = np.zeros((len(qs), n))
        for s, q in enumerate(qs):
            for i in range(n):
                A_H[s, :, i] = reg(model0, d0, q, z, eye[i])
            diag = [reg(model0, d0, q, eye[i], z) for i in range(n)]
            for c, (i, j) in enumerate(pairs):
                if i == j:
                    A_C[s, :, c] = diag[i]
                else:  # Y(e_i+e_j) = Γ_ii + Γ_jj + 2Γ_ij; C[r,(i,j)] = 2Γ_ij
                    A_C[s, :, c] = reg(model0, d0, q, eye[i] + eye[j], z) - diag[i] - diag[j]
            A_G[s] = reg(modelg, dg, q, z, z)
            if springs:
                g_sp[s] = spring_force(robot, springs, q)
        # centre the entries whose target is their mean
        self._ws = ws
        self._A = {}
        mean = lambda A: np.tensordot(ws, A, axes=(0, 0))
        H_c = A_H - mean(A_H)[None]
        if h_target == "diagonal":
            off = ~np.eye(n, dtype=bool)
            H_c[:, off] = A_H[:, off]
        C_c = A_C - mean(A_C)[None] if c_target == "constant" else A_C
        G_c = A_G - mean(A_G)[None] if g_target == "constant" else A_G
        S_c = g_sp - mean(g_sp)[None] if g_target == "constant" else g_sp
        self._gs = S_c
        self._A = {"H": (H_c, wh), "C": (C_c, wc), "G": (G_c, wg)}
        Q = np.zeros((npar, npar))
        for A, w in self._A.values():
            Aw = A * np.sqrt(ws).reshape((-1,) + (1,) * (A.ndim - 1))
            Aw = Aw * np.sqrt(w)[None, ..., None]
            Aw = Aw.reshape(-1, npar)
            Q += Aw.T @ Aw
        self.Q = 0.5 * (Q + Q.T)
        sw = ws[:, None] * wg[None, :]
        self.b = np.einsum("si,sip->p", sw * S_c, G_c)
        self.c = float(np.sum(sw * S_c ** 2))

    def value(self, pi=None) -> float:
        pi = self.robot.pi if pi is None else np.asarray(pi, dtype=float)
        return float(pi @ self.Q @ pi + 2 * self.b @ pi + self.c)

    def expression(self, pi_sx):
        import casadi as ca
        Q = ca.DM(self.Q)
        return ca.mtimes([pi_sx.T, Q, pi_sx]) + 2 * ca.dot(ca.DM(self.b), pi_sx) + self.c

    def contributions(self, pi=None) -> dict:
        pi = self.robot.pi if pi is None else np.asarray(pi, dtype=float)
        out = {}
        for key, (A, w) in self._A.items():
            vals = A @ pi + (self._gs if key == "G" else 0.0)
            out[key] = w * np.tensordot(self._ws, vals ** 2, axes=(0, 0))
        return out
