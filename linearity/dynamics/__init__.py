"""Symbolic equations of motion ``H(q) q̈ + C(q) q̇² + G(q) = τ`` in the report's layout.

``build_dynamics(robot, engine)`` returns a :class:`Dynamics` with CasADi functions
``H_fun(q, π)`` (N×N), ``C_fun(q, π)`` (N × N(N+1)/2, columns in :func:`pairs` order),
``G_fun(q, π, g)`` (N), all in SI units (q in rad or m, π in the report's order and
convention, g the gravity vector in the base frame in m/s²), and the exact coefficient
tensors (:attr:`Dynamics.coefficients`) from which the Linearity Index is integrated.

Engines:

* ``casadi``: Pinocchio's CasADi mode (needs ``pinocchio.casadi``); the default when present;
* ``regressor``: exact sums rebuilt from Pinocchio's numeric Jacobians (PyPI's ``pin``);
* ``ld``: the native Lipkin-Duffy derivation (:mod:`linearity.ld`).
"""
from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from .._pin import HAVE_CPIN
from ..errors import UserError
from .coefficients import CONST, Block, DynamicsCoefficients, build_coefficients, pairs
from .layout import qd_products

if TYPE_CHECKING:
    from ..models import Robot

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
        from ..ld.engine import LDDynamics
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
    def coefficients(self) -> DynamicsCoefficients:
        """Exact raw-basis coefficients (see :attr:`coefficients_from`)."""
        from .samplers import CasadiSampler, PinocchioSampler
        sampler: PinocchioSampler | CasadiSampler
        if self.coefficients_from == "pinocchio":
            sampler = PinocchioSampler(self.robot)
        else:
            spring_fun = None
            if self.robot.springs:
                from ..springs import spring_force
                spring_fun = lambda q: spring_force(self.robot, self.robot.springs, q)  # noqa: E731
            sampler = CasadiSampler(self.H_fun, self.G_fun, self.n, spring_fun)
        return build_coefficients(self.robot, sampler, progress=self._progress)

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
        from ..numbers import finite_array
        pi = finite_array(pi, "π")
        if pi.size != 10 * self.n:
            raise UserError(f"π has {pi.size} entries; {self.robot.name} needs {10 * self.n}")
        return pi

    def _g(self, g) -> np.ndarray:
        from ..models import check_gravity
        return self.robot.gravity if g is None else check_gravity(g)

    def H(self, q, pi=None) -> np.ndarray:
        """Generalized inertia matrix (N×N, kg·m² / kg)."""
        return np.array(self.H_fun(self.robot.check_q(q), self._pi(pi)))

    def C(self, q, pi=None) -> np.ndarray:
        """Centrifugal/Coriolis matrix in the report layout (N × N(N+1)/2)."""
        return np.array(self.C_fun(self.robot.check_q(q), self._pi(pi)))

    def G(self, q, pi=None, g=None) -> np.ndarray:
        """Gravity (and spring) vector (N), N·m or N."""
        return np.array(self.G_fun(self.robot.check_q(q), self._pi(pi), self._g(g))).reshape(-1)

    def tau(self, q, qd, qdd, pi=None, g=None) -> np.ndarray:
        """``H q̈ + C q̇² + G`` (N)."""
        qd = self.robot.check_q(qd, "qd")
        qdd = self.robot.check_q(qdd, "qdd")
        return self.H(q, pi) @ qdd + self.C(q, pi) @ qd_products(qd) + self.G(q, pi, g)


def build_dynamics(robot: Robot, engine: str = "auto", progress=None, coefficients_from: str = "auto") -> Dynamics:
    """The equations of motion of ``robot`` from ``engine`` (``auto`` = :func:`default_engine`)."""
    return Dynamics(robot, engine, progress, coefficients_from)


__all__ = ["Dynamics", "build_dynamics", "default_engine", "ENGINES", "pairs", "qd_products",
           "Block", "CONST", "DynamicsCoefficients"]
