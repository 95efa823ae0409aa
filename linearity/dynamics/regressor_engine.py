"""Engine ``regressor``: H and G as CasADi expressions of the exact factored form, built from
Pinocchio's numeric kinematics (works with PyPI's ``pin``).

The factors of :mod:`linearity.dynamics.factored` are constant matrices times the basis
functions of one joint each, so the CRBA recursion can be written symbolically without
``pinocchio.casadi``: composite parameters ``π^c_x = π_x + Σ_c Λ_c(q_c) π^c_c`` (children
first), Jacobian rows ``S_iᵀ A_{k}ᵀ ⋯`` down the tree, ``H_ij = row_i^{(j)} L_jᵀ π^c_j``,
``G_i = (−[g; 0]ᵀ ∏ A_kᵀ) L_iᵀ π^c_i``; C follows from H by automatic differentiation
(Christoffel symbols).  O(N²) symbolic 6×6 products: polynomial in N."""
from __future__ import annotations

import casadi as ca
import numpy as np

from . import basis as B
from .factored import Factored, factored_from_robot
from .layout import hcg_functions


def _value(W: np.ndarray, phi) -> ca.SX:
    """Σ_b φ_b W[b] as an SX matrix."""
    out = ca.SX.zeros(W.shape[1], W.shape[2])
    for b in range(W.shape[0]):
        if np.any(W[b]):
            out += phi[b] * ca.DM(W[b])
    return out


def regressor_functions(robot, fa: Factored | None = None) -> tuple[ca.Function, ca.Function, ca.Function]:
    """``H_fun(q, π)``, ``C_fun(q, π)``, ``G_fun(q, π, g)`` (SX) from the factored form."""
    if fa is None or not fa.has_kinematics:
        fa = factored_from_robot(robot)
    n = robot.n
    q = ca.SX.sym("q", n)
    pi = ca.SX.sym("pi", 10 * n)
    g = ca.SX.sym("g", 3)
    phis = [B.evaluate_casadi(k, q[d]) for d, k in enumerate(fa.kinds)]
    At = [_value(fa.factors[fa._A[k]][1], phis[k]) for k in range(n)]
    Lam = [_value(fa.factors[fa._lam[k]][1], phis[k]) for k in range(n)]
    from .factored import _E
    Lt = [ca.DM(np.stack([_E[a] @ fa.S[k] for a in range(10)], axis=1)) for k in range(n)]
    pc = [pi[10 * k:10 * k + 10] for k in range(n)]
    for k in reversed(range(n)):
        p = fa.parent[k]
        if p >= 0:
            pc[p] = pc[p] + ca.mtimes(Lam[k], pc[k])
    H = ca.SX.zeros(n, n)
    G = ca.SX.zeros(n, 1)
    rows: list[dict] = [{} for _ in range(n)]         # rows[j][i]: Jacobian column i in frame j, as a row
    grow: list = [None] * n                # −[g; 0] carried into frame j, as a row
    for j in range(n):
        p = fa.parent[j]
        prev, gprev = (rows[p], grow[p]) if p >= 0 else ({}, -ca.vertcat(g, ca.SX.zeros(3)).T)
        rows[j] = {i: ca.mtimes(r, At[j]) for i, r in prev.items()}
        rows[j][j] = ca.DM(fa.S[j]).T
        grow[j] = ca.mtimes(gprev, At[j])
        for i, r in rows[j].items():
            H[i, j] = ca.mtimes(ca.mtimes(r, Lt[j]), pc[j])
            H[j, i] = H[i, j]
        G[j] = ca.mtimes(ca.mtimes(grow[j], Lt[j]), pc[j])
    return hcg_functions(robot, H, G, q, pi, g)
