"""The report's layout of the equations of motion (docs/method.md §3, report eq. 2.20).

``H(q) q̈ + C(q) q̇² + G(q) = τ`` with ``q̇²`` the products ``q̇_i q̇_j`` (i ≤ j) in the order of
:func:`pairs`, and ``C[r,(i,j)] = 2Γ^r_ij`` for i < j, ``Γ^r_ii`` for i = j, where
``Γ^r_ij = ½(∂H_ri/∂q_j + ∂H_rj/∂q_i − ∂H_ij/∂q_r)``.
"""
from __future__ import annotations

import numpy as np

from .coefficients import pairs

__all__ = ["pairs", "qd_products", "christoffel_layout", "hcg_functions"]


def qd_products(qd: np.ndarray) -> np.ndarray:
    """The vector ``q̇²`` of products ``q̇_i q̇_j`` (i ≤ j) in :func:`pairs` order."""
    qd = np.asarray(qd, dtype=float)
    return np.array([qd[i] * qd[j] for i, j in pairs(len(qd))])


def christoffel_layout(H, q):
    """C in the report layout (N × N(N+1)/2) from a CasADi H (N×N, symmetric) and q."""
    import casadi as ca
    n = q.shape[0]
    dH = ca.jacobian(ca.vec(H), q)  # row i + n*j: ∂H_ij/∂q_k in column k

    def d(i, j, k):
        return dH[i + n * j, k]

    cols = []
    for i, j in pairs(n):
        fac = 1.0 if i < j else 0.5
        cols.append(ca.vertcat(*[fac * (d(r, i, j) + d(r, j, i) - d(i, j, r)) for r in range(n)]))
    return ca.horzcat(*cols)


def hcg_functions(robot, H, G, q, pi, g) -> tuple:
    """The engines' CasADi functions ``H(q, π)``, ``C(q, π)`` (Christoffel layout of H) and
    ``G(q, π, g)``, the robot's springs added to G (symbolic ``q``, ``pi``, ``g``)."""
    import casadi as ca
    if robot.springs:
        from ..model.springs import spring_force_casadi
        G = G + spring_force_casadi(robot, robot.springs, q)
    C = christoffel_layout(H, q)
    return (ca.Function("H", [q, pi], [H], ["q", "pi"], ["H"]),
            ca.Function("C", [q, pi], [C], ["q", "pi"], ["C"]),
            ca.Function("G", [q, pi, g], [G], ["q", "pi", "g"], ["G"]))
