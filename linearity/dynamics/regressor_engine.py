"""Engine ``regressor``: H and G rebuilt exactly from Pinocchio's numeric Jacobians.

The coefficients (:mod:`linearity.dynamics.coefficients`) are sampled with
:class:`~linearity.dynamics.samplers.PinocchioSampler`; the CasADi functions evaluate the
trigonometric/polynomial sums as compact MX graphs (one constant-matrix product per joint of
each block); C follows from H by automatic differentiation of that exact expression
(Christoffel symbols).  Works with PyPI's ``pin``."""
from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse as sp

from .. import basis as B
from .coefficients import CONST, Block, DynamicsCoefficients
from .layout import christoffel_layout


def _contract_mx(coef: np.ndarray, phis: list) -> ca.MX:
    """Σ_α coef[:, α] Π_d φ_d[α_d] as an MX column (length coef.shape[0])."""
    ncols = coef.shape[0]
    if coef.ndim == 1:
        return ca.MX(ca.DM(coef))
    sizes = coef.shape[1:]
    m = coef.reshape((-1, sizes[-1]), order="F")
    v = ca.mtimes(ca.DM(sp.csc_matrix(m)), phis[-1])
    for k in range(len(sizes) - 2, -1, -1):
        v = ca.mtimes(ca.reshape(v, -1, sizes[k]), phis[k])
    return ca.reshape(v, ncols, 1)


def regressor_functions(robot, coeffs: DynamicsCoefficients) -> tuple[ca.Function, ca.Function, ca.Function]:
    """``H_fun(q, π)``, ``C_fun(q, π)``, ``G_fun(q, π, g)`` as MX functions of the exact sums."""
    n = robot.n
    q = ca.MX.sym("q", n)
    pi = ca.MX.sym("pi", 10 * n)
    g = ca.MX.sym("g", 3)
    phis = [B.evaluate_casadi(k, q[d]) for d, k in enumerate(coeffs.kinds)]

    def value(entry: dict[int, Block], gravity: bool = False) -> ca.MX:
        acc = ca.MX(0)
        for key, blk in entry.items():
            ph = [phis[d] for d in blk.dims]
            if key == CONST:
                acc += _contract_mx(blk.coef, ph)[0]
            elif gravity:                                   # coef: 3, 10, *sizes
                y = _contract_mx(blk.coef.reshape((30,) + blk.coef.shape[2:], order="F"), ph)
                acc += ca.mtimes(ca.mtimes(g.T, ca.reshape(y, 3, 10)), pi[10 * key:10 * key + 10])
            else:
                acc += ca.dot(_contract_mx(blk.coef, ph), pi[10 * key:10 * key + 10])
        return acc

    Hrows = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            Hrows[i][j] = Hrows[j][i] = value(coeffs.H[(i, j)])
    H = ca.vertcat(*[ca.horzcat(*r) for r in Hrows])
    G = ca.vertcat(*[value(coeffs.G[i], gravity=True) for i in range(n)])
    # springs with a free length are not trigonometric polynomials: not in the coefficients
    nonpoly = [s for s in (getattr(robot, "springs", None) or []) if s.free_length != 0.0]
    if nonpoly:
        from ..springs import spring_force_casadi
        G = G + spring_force_casadi(robot, nonpoly, q)
    C = christoffel_layout(H, q)
    return (ca.Function("H", [q, pi], [H], ["q", "pi"], ["H"]),
            ca.Function("C", [q, pi], [C], ["q", "pi"], ["C"]),
            ca.Function("G", [q, pi, g], [G], ["q", "pi", "g"], ["G"]))
