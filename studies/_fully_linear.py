"""The report's fully linear ODTÜ-ASELSAN parameter set (eq. 2.50), made physically consistent
(a study helper of ``odtu_aselsan_control.py`` and ``pi_vs_le.py``: it holds for that one arm's
kinematics, so it is not part of the library).

With links 2 and 3 free, :func:`linearity.index.conditions.linear_conditions` finds that LE = 0
exactly when (docs/method.md §5.7)

    y2 = XY2 = YZ2 = 0,  XZ2 = a23 m3 z3,  XX2 = YY2 + a23² m3,  m2 = −a23 m3 / x2,
    x3 = y3 = XY3 = XZ3 = YZ3 = 0,  XX3 = YY3.

Those equations leave many parameter sets; :func:`fully_linear_design` picks one that a real
body could have, keeping as much of the published arm as it can.  The conditions hold for the
kinematics of the ODTÜ-ASELSAN arm (three revolute joints, α12 = −π/2, a12 = 0, α23 = 0,
S33 = 0, gravity along axis 1); other robots are refused.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from linearity._util.errors import UserError
from linearity.model import params as P

if TYPE_CHECKING:
    from linearity.model.robot import Robot

_TOL = 1e-12


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def odtu_link_length(robot: Robot) -> float:
    """a23 (m) of a robot with the ODTÜ-ASELSAN kinematics; :class:`UserError` otherwise."""
    m = robot.model
    if robot.n != 3 or any(m.joints[j].shortname() != "JointModelRZ" for j in (1, 2, 3)):
        raise UserError(f"{robot.name}: the eq. 2.50 design needs three revolute joints about their z axes")
    p2, p3 = m.jointPlacements[2], m.jointPlacements[3]
    ok = (np.allclose(p2.rotation, _rot_x(-np.pi / 2), atol=_TOL) and abs(p2.translation[0]) < _TOL
          and np.allclose(p3.rotation, np.eye(3), atol=_TOL) and np.allclose(p3.translation[1:], 0.0, atol=_TOL)
          and np.allclose(m.jointPlacements[1].rotation, np.eye(3), atol=_TOL))
    g = robot.gravity
    if not ok or float(np.linalg.norm(g[:2])) > _TOL * max(1.0, float(np.linalg.norm(g))):
        raise UserError(f"{robot.name}: the eq. 2.50 design needs the ODTÜ-ASELSAN kinematics "
                        "(α12 = −π/2, a12 = 0, α23 = 0, S33 = 0, gravity along axis 1)")
    return float(p3.translation[0])


def fully_linear_design(robot: Robot, sx2: float = 1e-3, sz2: float = 1e-3) -> Robot:
    """The LE = 0 design of report eq. 2.50 (module docstring), made physically consistent.

    Kept from the original: m3, z3, ZZ3 and x2.  Imposed: the equations of eq. 2.50.  Free
    choices (consistent by construction):

    * link 3: XX3 = YY3 = the mean of the original XX3 and YY3;
    * link 2: z2 = z3 (then the inertia of link 2 about its centre of mass is diagonal), and
      its mass spread about the centre of mass is ``Σ = diag(sx2, sy2, sz2)`` (kg·m²) with
      ``sx2``, ``sz2`` small and ``sy2`` fixed by ``XX2 − YY2 = a23² m3``: a counterweight bar
      along y2 (about 0.4 m long for the report's arm).

    Returns a new :class:`~linearity.model.robot.Robot` (report-order π about the joint-frame
    origins); link 2's mass becomes ``−a23 m3 / x2`` (≈ 24.7 kg for the report's arm)."""
    a23 = odtu_link_length(robot)
    if sx2 <= 0 or sz2 <= 0:
        raise UserError("sx2 and sz2 (link 2's mass spread, kg·m²) must be positive")
    pi = robot.pi.reshape(robot.n, P.N_PARAMS).copy()
    l2, l3 = P.LinkInertia.from_report(pi[1]), P.LinkInertia.from_report(pi[2])
    m3, z3 = l3.mass, float(l3.com[2])
    x2 = float(l2.com[0])
    if not x2 * a23 < 0:
        raise UserError(f"{robot.name}: m2 = −a23 m3 / x2 needs x2 of the opposite sign to a23 "
                        f"(x2 = {x2:g} m, a23 = {a23:g} m)")
    m2 = -a23 * m3 / x2
    # link 3: about O3 diag(XX3, XX3, ZZ3), centre of mass (0, 0, z3)
    xx3 = 0.5 * (pi[2, 0] + pi[2, 3])
    io3 = np.diag([xx3, xx3, pi[2, 5]])
    c3 = np.array([0.0, 0.0, z3])
    pi[2] = P.report_vector(m3, c3, io3 - m3 * (np.dot(c3, c3) * np.eye(3) - np.outer(c3, c3)))
    # link 2: centre of mass (x2, 0, z3), spread Σ about it
    c2 = np.array([x2, 0.0, z3])
    sy2 = a23 ** 2 * m3 + m2 * x2 ** 2 + sx2            # XX2 − YY2 = Σyy,O − Σxx,O = a23² m3
    sig = np.diag([sx2, sy2, sz2])
    pi[1] = P.report_vector(m2, c2, np.trace(sig) * np.eye(3) - sig)
    _check_eq_2_50(pi[1], pi[2], a23)
    return robot.with_pi(pi.reshape(-1), name="fully linear (eq. 2.50)")


def _check_eq_2_50(p2: np.ndarray, p3: np.ndarray, a23: float) -> None:
    """The equations of eq. 2.50 on the result (report order XX XY XZ YY YZ ZZ MX MY MZ M)."""
    residuals = [p2[7], p2[1], p2[4], p2[2] - a23 * p3[8], p2[0] - (a23 ** 2 * p3[9] + p2[3]),
                 p2[9] + a23 * p3[9] / (p2[6] / p2[9]),
                 p3[6], p3[7], p3[1], p3[2], p3[4], p3[0] - p3[3]]
    if max(abs(float(r)) for r in residuals) > 1e-9:
        raise AssertionError("the fully linear design does not satisfy eq. 2.50")
