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


#: a physically valid reference π per link (unit mass and inertia at the origin)
_PI_REF = [1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]


def _linear_in(expr: ca.SX, pi: ca.SX) -> ca.SX:
    """The same expression written as ``(∂expr/∂π)(π_ref) · π``.

    Pinocchio's spatial algebra stores a centre of mass ``h/m`` and combines inertias by
    mass-weighted averages, so its expression is a *rational* function of π that equals the
    true linear one wherever the composite masses are non-zero, and divides by zero (or
    cancels badly) elsewhere.  Its derivative at any regular point is the exact linear
    coefficient, so this form is exact for every π, including the non-physical ones a
    design or an identification step may visit."""
    n_links = pi.shape[0] // 10
    J = ca.jacobian(ca.vec(expr), pi)
    J = ca.substitute(J, pi, ca.DM(_PI_REF * n_links))
    return ca.reshape(ca.mtimes(J, pi), expr.shape[0], expr.shape[1])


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
    H = _linear_in(ca.triu(Hu) + ca.triu(Hu, False).T, pi)
    cmodel.gravity = cpin.Motion(ca.vertcat(g, ca.SX.zeros(3)))
    cdata = cmodel.createData()
    G = _linear_in(cpin.computeGeneralizedGravity(cmodel, cdata, q), pi)
    if robot.springs:
        from ..springs import spring_force_casadi
        G = G + spring_force_casadi(robot, robot.springs, q)
    C = christoffel_layout(H, q)
    return (ca.Function("H", [q, pi], [H], ["q", "pi"], ["H"]),
            ca.Function("C", [q, pi], [C], ["q", "pi"], ["C"]),
            ca.Function("G", [q, pi, g], [G], ["q", "pi", "g"], ["G"]))
