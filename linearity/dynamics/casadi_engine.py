"""Engine ``casadi``: Pinocchio's CasADi mode (``pinocchio.casadi``) with a symbolic
``cpin.Inertia`` per link.  H from CRBA, G from the generalized gravity with a symbolic
gravity vector, C from H by the Christoffel symbols.  Needs a Pinocchio built with CasADi
support (not PyPI's ``pin``; see the README)."""
from __future__ import annotations

import casadi as ca

from .. import params as P
from .._pin import HAVE_CPIN, cpin
from ..errors import UserError
from .layout import christoffel_layout


def casadi_functions(robot) -> tuple[ca.Function, ca.Function, ca.Function]:
    """``H_fun(q, π)``, ``C_fun(q, π)``, ``G_fun(q, π, g)`` as SX functions."""
    if not HAVE_CPIN:
        raise UserError("engine 'casadi' needs pinocchio.casadi, which PyPI's pin lacks; use "
                        "--engine regressor (exact, the default then) or install conda-forge's pinocchio")
    n = robot.n
    q = ca.SX.sym("q", n)
    pi = ca.SX.sym("pi", 10 * n)
    g = ca.SX.sym("g", 3)
    dp = pi[P.permutation_pinocchio_from_report(n).tolist()]
    cmodel = cpin.Model(robot.model)
    for j in range(n):
        cmodel.inertias[j + 1] = cpin.Inertia.FromDynamicParameters(dp[10 * j:10 * j + 10])
    cdata = cmodel.createData()
    Hu = cpin.crba(cmodel, cdata, q)
    H = ca.triu(Hu) + ca.triu(Hu, False).T
    cmodel.gravity = cpin.Motion(ca.vertcat(g, ca.SX.zeros(3)))
    cdata = cmodel.createData()
    G = cpin.computeGeneralizedGravity(cmodel, cdata, q)
    if robot.springs:
        from ..springs import spring_force_casadi
        G = G + spring_force_casadi(robot, robot.springs, q)
    C = christoffel_layout(H, q)
    return (ca.Function("H", [q, pi], [H], ["q", "pi"], ["H"]),
            ca.Function("C", [q, pi], [C], ["q", "pi"], ["C"]),
            ca.Function("G", [q, pi, g], [G], ["q", "pi", "g"], ["G"]))
