"""Symbolic equations of motion ``H(q) q̈ + C(q) q̇² + G(q) = τ`` in the report's layout.

``build_dynamics(robot, engine)`` returns a :class:`Dynamics` with CasADi functions
``H_fun(q, π)`` (N×N), ``C_fun(q, π)`` (N × N(N+1)/2, columns in :func:`pairs` order),
``G_fun(q, π, g)`` (N), all in SI units (q in rad or m, π in the report's order and
convention, g the gravity vector in the base frame in m/s²), and the exact factored form
(:attr:`Dynamics.coefficients`, :mod:`linearity.dynamics.factored`) from which the Linearity
Index is integrated.  Numbers at given points (:meth:`Dynamics.H`, ``C``, ``G``, ``tau``)
come from Pinocchio's numeric CRBA, RNEA and generalized gravity (springs added) for the
``casadi`` and ``regressor`` engines, and from the LD engine's own functions for ``ld``:
no symbolic build and no coefficient tensors, so they cost milliseconds at any N.

Engines:

* ``casadi``: Pinocchio's CasADi mode (needs ``pinocchio.casadi``); the default when present;
* ``regressor``: a symbolic CRBA of the factored form from Pinocchio's numeric kinematics (PyPI's ``pin``);
* ``ld``: the native Lipkin-Duffy derivation (:mod:`linearity.dynamics.ld`).
"""
from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from .._util.errors import UserError
from .._util.pin import HAVE_CPIN
from .coefficients import Block, build_coefficients
from .factored import CONST, Factored, factored_from_blocks, factored_from_robot, pairs
from .layout import qd_products

if TYPE_CHECKING:
    from ..model.robot import Robot

ENGINES = ("casadi", "regressor", "ld")


def default_engine() -> str:
    """``casadi`` when ``pinocchio.casadi`` imports, else ``regressor``."""
    return "casadi" if HAVE_CPIN else "regressor"


class Dynamics:
    """H, C, G of one robot from one engine (see the module docstring)."""

    def __init__(self, robot: Robot, engine: str = "auto", progress=None, coefficients_from: str = "auto"):
        engine = default_engine() if engine in (None, "auto") else engine
        if engine not in ENGINES:
            raise UserError(f"unknown engine '{engine}'; choose one of {', '.join(ENGINES)}")
        if coefficients_from not in ("auto", "pinocchio", "self"):
            raise UserError("coefficients_from must be auto, pinocchio or self")
        if engine == "casadi":
            from .casadi_engine import casadi_functions  # noqa: F401  (fails early, with a clear error, without cpin)
        self.robot = robot
        self.engine = engine
        self.n = robot.n
        self.pairs = pairs(self.n)
        self._progress = progress
        #: where the exact coefficients come from: Pinocchio's numeric Jacobians (fast) or this
        #: engine's own CasADi functions (``self``; the default for ``ld``, whose LE must come
        #: from its own expressions).  Both give the same numbers (tested).
        if engine == "regressor" or coefficients_from == "auto":
            coefficients_from = "self" if engine == "ld" else "pinocchio"
        self.coefficients_from = coefficients_from

    @cached_property
    def _functions(self):
        if self.engine == "casadi":
            from .casadi_engine import casadi_functions
            return casadi_functions(self.robot)
        if self.engine == "regressor":
            from .regressor_engine import regressor_functions
            return regressor_functions(self.robot, self.coefficients)
        from .ld.engine import LDDynamics
        ld = LDDynamics(self.robot)
        return ld.H_fun, ld.C_fun, ld.G_fun

    @property
    def H_fun(self):
        """CasADi ``H(q[N], pi[10N]) -> N×N``."""
        return self._functions[0]

    @property
    def C_fun(self):
        """CasADi ``C(q[N], pi[10N]) -> N × N(N+1)/2`` (report layout, :attr:`pairs` order)."""
        return self._functions[1]

    @property
    def G_fun(self):
        """CasADi ``G(q[N], pi[10N], g[3]) -> N`` (gravity and springs)."""
        return self._functions[2]

    @cached_property
    def coefficients(self) -> Factored:
        """Exact factored H, C, G (see :attr:`coefficients_from`): from Pinocchio's numeric
        kinematics (O(N²) numbers), or, for ``self``, by sampling this engine's own CasADi
        functions on the exact grid (exponential in N; small robots, guarded)."""
        if self.coefficients_from == "pinocchio":
            return factored_from_robot(self.robot)
        from .guard import check_dense_sampling
        from .samplers import CasadiSampler
        check_dense_sampling(self.robot, getattr(self, "max_memory", None))
        spring_fun = None
        if self.robot.springs:
            from ..model.springs import spring_force
            spring_fun = lambda q: spring_force(self.robot, self.robot.springs, q)  # noqa: E731
        sampler = CasadiSampler(self.H_fun, self.G_fun, self.n, spring_fun)
        co = build_coefficients(self.robot, sampler, progress=self._progress)
        return factored_from_blocks(self.robot, co.H, co.G)

    def __repr__(self) -> str:
        return f"Dynamics({self.robot.name!r}, engine={self.engine!r}, n={self.n})"

    def __str__(self) -> str:
        return (f"equations of motion of {self.robot.name} ({self.n} joints, engine {self.engine}): "
                f"H {self.n}×{self.n}, C {self.n}×{len(self.pairs)}, G {self.n}")

    def to_dict(self) -> dict:
        """JSON-ready facts: model, engine, size, the q̇² pair order (1-based)."""
        return {"model": self.robot.name, "engine": self.engine, "n": self.n,
                "coefficients_from": self.coefficients_from,
                "pairs": [[i + 1, j + 1] for i, j in self.pairs]}

    # ------------------------------------------------------------------ numbers
    def _pi(self, pi) -> np.ndarray:
        if pi is None:
            return self.robot.pi
        from .._util.numbers import finite_array
        pi = finite_array(pi, "π")
        if pi.size != 10 * self.n:
            raise UserError(f"π has {pi.size} entries; {self.robot.name} needs {10 * self.n}")
        return pi

    def _g(self, g) -> np.ndarray:
        from ..model.robot import check_gravity
        return self.robot.gravity if g is None else check_gravity(g)

    def _numeric(self) -> bool:
        return self.engine != "ld"

    def _regressor(self, q, qd, qdd, g=None) -> np.ndarray:
        """Pinocchio's joint-torque regressor (N × 10N, report parameter order), linear in π
        for every π (physical or not)."""
        from .._util.pin import pin
        m = self.robot.model if g is None else self.robot.with_gravity(self._g(g)).model
        d = m.createData()
        Y = np.asarray(pin.computeJointTorqueRegressor(m, d, q, qd, qdd))
        # columns are Pinocchio's dynamic parameters; map to the report's order
        return Y @ self._perm

    @cached_property
    def _perm(self) -> np.ndarray:
        from ..model.params import pinocchio_from_report
        return np.column_stack([pinocchio_from_report(e) for e in np.eye(10 * self.n)])

    def H(self, q, pi=None) -> np.ndarray:
        """Generalized inertia matrix (N×N, kg·m² / kg)."""
        q = self.robot.check_q(q)
        if not self._numeric():
            return np.array(self.H_fun(q, self._pi(pi)))
        from .._util.pin import pin, symmetric
        if pi is None:
            m = self.robot.model
            h = np.asarray(pin.crba(m, m.createData(), q))
            return symmetric(h)
        p = self._pi(pi)
        n, zero, eye = self.n, np.zeros(self.n), np.eye(self.n)
        g0 = self._regressor(q, zero, zero, np.zeros(3)) @ p
        return np.column_stack([self._regressor(q, zero, eye[k], np.zeros(3)) @ p - g0 for k in range(n)])

    def C(self, q, pi=None) -> np.ndarray:
        """Centrifugal/Coriolis matrix in the report layout (N × N(N+1)/2): column (i, j) from
        RNEA (or its regressor, for a given π) with q̇ = e_i (+ e_j) and q̈ = 0."""
        q = self.robot.check_q(q)
        if not self._numeric():
            return np.array(self.C_fun(q, self._pi(pi)))
        from .rnea import c_columns, rnea_c
        if pi is None:
            m = self.robot.model
            return rnea_c(m, m.createData(), q)
        p, zero = self._pi(pi), np.zeros(self.n)
        return c_columns(lambda v: self._regressor(q, v, zero, np.zeros(3)) @ p, self.n)

    def G(self, q, pi=None, g=None) -> np.ndarray:
        """Gravity (and spring) vector (N), N·m or N."""
        q = self.robot.check_q(q)
        if not self._numeric():
            return np.array(self.G_fun(q, self._pi(pi), self._g(g))).reshape(-1)
        from .._util.pin import pin
        if pi is None:
            rob = self.robot if g is None else self.robot.with_gravity(self._g(g))
            out = np.asarray(pin.computeGeneralizedGravity(rob.model, rob.model.createData(), q)).copy()
        else:
            zero = np.zeros(self.n)
            out = self._regressor(q, zero, zero, self._g(g)) @ self._pi(pi)
        if self.robot.springs:
            from ..model.springs import spring_force
            out = out + spring_force(self.robot, self.robot.springs, q)
        return out

    def tau(self, q, qd, qdd, pi=None, g=None) -> np.ndarray:
        """``H q̈ + C q̇² + G`` (N)."""
        qd = self.robot.check_q(qd, "qd")
        qdd = self.robot.check_q(qdd, "qdd")
        return self.H(q, pi) @ qdd + self.C(q, pi) @ qd_products(qd) + self.G(q, pi, g)


def build_dynamics(robot: Robot, engine: str = "auto", progress=None, coefficients_from: str = "auto") -> Dynamics:
    """The equations of motion of ``robot`` from ``engine`` (``auto`` = :func:`default_engine`)."""
    return Dynamics(robot, engine, progress, coefficients_from)


__all__ = ["Dynamics", "build_dynamics", "default_engine", "ENGINES", "pairs", "qd_products",
           "Block", "CONST", "Factored"]
