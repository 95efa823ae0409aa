"""The native Lipkin-Duffy engine behind ``build_dynamics(robot, engine="ld")``.

``LDDynamics(robot)`` converts the robot to a modified-DH table (numeric kinematics), derives
H, C, G in LD form with symbolic inertial parameters (:mod:`linearity.dynamics.ld.lagrange`) and
exposes them as CasADi Functions of ``q`` (N), ``π`` (10N, report order, in the robot's
own joint frames; mapped to the DH frames by the constant matrix ``K``) and ``g`` (3, base
frame, m/s²).  Spring forces (``robot.springs``) are added to G.
"""
from __future__ import annotations

import time
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
import symengine as se

from .chain import SymChain, make_chain
from .dh import param_map, table_from_robot
from .lagrange import Equations, derive, pairs
from .to_casadi import Translator, casadi_mats

if TYPE_CHECKING:
    from ...model.robot import Robot


def chain_env(eq: Equations, q, pi_dh, g0) -> dict:
    """Values (CasADi) of every symbol of a numeric-kinematics chain's equations."""
    ch: SymChain = eq.chain
    tab = ch.table
    assert tab is not None, "a numeric-kinematics chain carries its DH table"
    env = {}
    for i in range(1, ch.n + 1):
        jt = tab.joints[i - 1]
        if ch.kinds[i - 1] == "revolute":
            th = q[i - 1] + float(jt.theta)
            env[ch.ct[i]] = ca.cos(th)
            env[ch.st[i]] = ca.sin(th)
        else:
            env[ch.S[i]] = q[i - 1] + float(jt.S)
    for k, s in enumerate(ch.pi):
        if isinstance(s, se.Symbol):
            env[s] = pi_dh[k]
    for k, s in enumerate(ch.g):
        if isinstance(s, se.Symbol):
            env[s] = g0[k]
    return env


def equations_functions(eq: Equations, K: np.ndarray | None = None, base_R: np.ndarray | None = None,
                        name: str = "ld"):
    """CasADi ``H_fun(q, pi)``, ``C_fun(q, pi)``, ``G_fun(q, pi, g)`` of numeric-kinematics
    equations whose inertial parameters are the symbols ``ch.pi`` (in the DH frames).
    ``pi`` of the Functions is ``K⁻¹``-side: ``π_DH = K π``; ``g`` is in the base frame."""
    ch = eq.chain
    n = ch.n
    q = ca.SX.sym("q", n)
    pi = ca.SX.sym("pi", 10 * n)
    g = ca.SX.sym("g", 3)
    K = np.eye(10 * n) if K is None else K
    R0 = np.eye(3) if base_R is None else base_R
    pi_dh = ca.mtimes(ca.DM(K), pi)
    g0 = ca.mtimes(ca.DM(R0.T), g)
    env = chain_env(eq, q, pi_dh, g0)
    env.update(casadi_mats(eq.alg, env))
    tr = Translator(env)
    H = ca.SX.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            H[i, j] = tr(eq.H[i][j])
            H[j, i] = H[i, j]
    npairs = n * (n + 1) // 2
    C = ca.SX.zeros(n, npairs)
    for r in range(n):
        for k in range(npairs):
            C[r, k] = tr(eq.C[r][k])
    G = ca.SX.zeros(n, 1)
    for r in range(n):
        G[r] = tr(eq.G[r])
    return (ca.Function(f"H_{name}", [q, pi], [H], ["q", "pi"], ["H"]),
            ca.Function(f"C_{name}", [q, pi], [C], ["q", "pi"], ["C"]),
            ca.Function(f"G_{name}", [q, pi, g], [G], ["q", "pi", "g"], ["G"]))


class LDDynamics:
    """H, C, G of a :class:`linearity.model.robot.Robot` derived natively in LD form.

    Attributes: ``table`` (DH), ``K`` (π_DH = K π), ``equations`` (symbolic, level ``semi``),
    ``H_fun``, ``C_fun``, ``G_fun`` (CasADi), ``pairs`` (0-based q̇² order), ``derive_time`` (s)."""

    engine = "ld"

    def __init__(self, robot: Robot, level: str = "semi"):
        t0 = time.perf_counter()
        self.robot = robot
        self.n = robot.n
        self.table = table_from_robot(robot)
        self.K = param_map(self.table)
        chain = make_chain(self.table, symbolic_kinematics=False, symbolic_inertia=True)
        springs_U = None
        self.springs = list(getattr(robot, "springs", []) or [])
        if self.springs:
            from .springs_ld import spring_energy
            springs_U = spring_energy(chain, self.table, self.springs)
        self.equations = derive(chain, level, springs_U=springs_U)
        self.H_fun, self.C_fun, self.G_fun = equations_functions(self.equations, self.K, self.table.base_R)
        self.pairs = pairs(self.n)
        self.derive_time = time.perf_counter() - t0

    # ------------------------------------------------------------------ numpy conveniences
    def _pi(self, pi):
        return self.robot.pi if pi is None else np.asarray(pi, dtype=float).reshape(-1)

    def H(self, q, pi=None) -> np.ndarray:
        return np.array(self.H_fun(np.asarray(q, float), self._pi(pi)))

    def C(self, q, pi=None) -> np.ndarray:
        return np.array(self.C_fun(np.asarray(q, float), self._pi(pi)))

    def G(self, q, pi=None, g=None) -> np.ndarray:
        g = self.robot.gravity if g is None else np.asarray(g, dtype=float)
        return np.array(self.G_fun(np.asarray(q, float), self._pi(pi), g)).reshape(-1)

    def qd2(self, qd) -> np.ndarray:
        qd = np.asarray(qd, float)
        return np.array([qd[i] * qd[j] for i, j in self.pairs])

    def tau(self, q, qd, qdd, pi=None, g=None) -> np.ndarray:
        """``H q̈ + C q̇² + G`` (N·m or N)."""
        return self.H(q, pi) @ np.asarray(qdd, float) + self.C(q, pi) @ self.qd2(qd) + self.G(q, pi, g)
