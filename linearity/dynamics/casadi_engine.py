"""Engine ``casadi``: Pinocchio's CasADi mode (``pinocchio.casadi``).

Pinocchio computes the link Jacobians symbolically in q (``cpin.computeJointJacobians`` on a
``cpin.Model`` cast to SX), and the inertial parameters enter as symbols through each link's
spatial inertia about its frame origin, written directly in π (report order):

``H(q, π) = Σ_n J_nᵀ M_n(π_n) J_n``,  ``M_n = [[m·1, −[h]×], [[h]×, I_O]]`` (linear; angular),
``G(q, π, g) = −Σ_n J_nᵀ [m g_n; h × g_n]``,  ``g_n = R_nᵀ g`` (gravity in the link frame),

and C follows from H by the Christoffel symbols.  This is the composite-rigid-body sum of
CRBA with the inertias kept apart, so it is exactly linear in π for every π.  (A symbolic
``cpin.Inertia`` stores ``h/m`` and Pinocchio combines inertias by mass-weighted averages,
which makes ``cpin.crba`` a rational function of π that divides by zero where composite
masses vanish; the tests compare both forms against numeric CRBA and RNEA.)  Needs a
Pinocchio built with CasADi support (not PyPI's ``pin``; see the README)."""
from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca

from .._util.errors import UserError
from .._util.pin import HAVE_CPIN, cpin
from .layout import hcg_functions

if TYPE_CHECKING:
    from ..model.robot import Robot


def _skew(v) -> ca.SX:
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0))


def spatial_inertia(p) -> ca.SX:
    """6×6 spatial inertia about the frame origin (Pinocchio's linear; angular order) from a
    report-order 10-vector ``(XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M)``."""
    xx, xy, xz, yy, yz, zz, mx, my, mz, m = [p[k] for k in range(10)]
    hx = _skew([mx, my, mz])
    I = ca.vertcat(ca.horzcat(xx, xy, xz), ca.horzcat(xy, yy, yz), ca.horzcat(xz, yz, zz))
    return ca.vertcat(ca.horzcat(m * ca.SX.eye(3), -hx), ca.horzcat(hx, I))


def casadi_functions(robot: Robot) -> tuple[ca.Function, ca.Function, ca.Function]:
    """``H_fun(q, π)``, ``C_fun(q, π)``, ``G_fun(q, π, g)`` as SX functions."""
    if not HAVE_CPIN:
        raise UserError("engine 'casadi' needs pinocchio.casadi, which PyPI's pin lacks; use "
                        "--engine regressor (exact, the default then) or install conda-forge's pinocchio")
    n = robot.n
    q = ca.SX.sym("q", n)
    pi = ca.SX.sym("pi", 10 * n)
    g = ca.SX.sym("g", 3)
    cmodel = cpin.Model(robot.model)
    cdata = cmodel.createData()
    cpin.computeJointJacobians(cmodel, cdata, q)     # also places every joint frame (oMi)
    H = ca.SX.zeros(n, n)
    G = ca.SX.zeros(n, 1)
    for j in range(1, n + 1):
        J = cpin.getJointJacobian(cmodel, cdata, j, cpin.ReferenceFrame.LOCAL)
        p = pi[10 * (j - 1):10 * j]
        H += ca.mtimes([J.T, spatial_inertia(p), J])
        g_link = ca.mtimes(cdata.oMi[j].rotation.T, g)
        wrench = ca.vertcat(p[9] * g_link, ca.cross(p[6:9], g_link))
        G -= ca.mtimes(J.T, wrench)
    return hcg_functions(robot, H, G, q, pi, g)
