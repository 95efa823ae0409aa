"""The core both indices build on: a quadratic form ``π̃ᵀQ̃π̃`` in ``π̃ = [π, 1]``.

:class:`QuadraticIndex` holds ``Q`` (P × P), ``b`` (P) and ``c`` with ``Q̃ = [[Q, b], [bᵀ, c]]``
positive semidefinite (P = 10N), and writes once what :class:`~linearity.index.le.LinearityIndex`
and :class:`~linearity.index.torque.TorqueIndex` share: the checks of their inputs (targets,
region, gravity, π), the value, the gradient, CasADi expressions and functions, and the
JSON-ready ``to_dict``.  A subclass builds ``Q̃`` (:meth:`_build`) and gives its contributions.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._util.errors import UserError
from .._util.numbers import finite_array
from .._util.result import Result
from ..dynamics import Dynamics, build_dynamics, pairs
from ..dynamics.integrate import box_volume
from .region import check_region

if TYPE_CHECKING:
    from ..model.robot import Robot

H_TARGETS = ("constant", "diagonal")
C_TARGETS = ("zero", "constant")
G_TARGETS = ("constant", "zero")


def check_targets(h_target: str, c_target: str, g_target: str) -> None:
    """The targets of H, C and G, each one of its allowed names (else a one-line error)."""
    for name, val, allowed in (("h_target", h_target, H_TARGETS), ("c_target", c_target, C_TARGETS),
                               ("g_target", g_target, G_TARGETS)):
        if val not in allowed:
            raise UserError(f"{name} must be one of {', '.join(allowed)}, got '{val}'")


def clean_psd(Q: np.ndarray) -> np.ndarray:
    """Rows whose diagonal is at rounding level (≤ 1e-15 of the largest diagonal) are zero in
    a positive semidefinite matrix (|Q_ij| ≤ √(Q_ii Q_jj)); set them to exact zeros so that
    rounding noise off the diagonal does not make Q indefinite."""
    d = np.diag(Q)
    zero = np.abs(d) <= 1e-15 * max(float(np.abs(d).max(initial=0.0)), 1e-300)
    if zero.any():
        Q = Q.copy()
        Q[zero, :] = 0.0
        Q[:, zero] = 0.0
    return Q


class QuadraticIndex(Result):
    """``I(π) = πᵀQπ + 2bᵀπ + c ≥ 0`` over a box of joint space (see the module docstring).

    Subclasses set :attr:`name` (the CasADi function's output) and :attr:`what` (how errors
    name the index), call :meth:`_setup` and then :meth:`_set_form` from their ``_build``.
    """

    #: the value's name in :meth:`function` ("LE", "LE_tau")
    name: ClassVar[str] = "I"
    #: how messages name the index
    what: ClassVar[str] = "the index"
    #: the index supports coupled mimic coordinates (``--mimic couple``, :mod:`linearity.index.coupled`)
    coupled_ok: ClassVar[bool] = False
    robot: Robot
    n: int
    P: int
    Q: np.ndarray
    b: np.ndarray
    c: float
    _Qt: np.ndarray

    def _setup(self, robot: Robot, region, h_target: str, c_target: str, g_target: str,
               gravity: ArrayLike | None, dynamics: Dynamics | None, engine: str, progress,
               max_memory: float | None) -> None:
        """Check and store the inputs every index has (before the build)."""
        check_targets(h_target, c_target, g_target)
        cp = getattr(robot, "coupling", None)
        coupled = cp is not None
        if coupled and not self.coupled_ok:
            robot.require_uncoupled(self.what)
        if coupled and getattr(robot, "springs", None):
            raise UserError(f"{self.what} on coupled mimic joints does not take springs; lock the gripper "
                            "(--mimic lock) or leave out --springs")
        if getattr(robot, "springs", None):
            from ..model.springs import require_polynomial
            require_polynomial(robot.springs, self.what)
        robot.recheck(self.what)  # the robot may have been changed after loading
        self.robot = robot
        #: the coordinates the index is over: the joints, or the independent joints of a coupling
        self.n = robot.n if cp is None else cp.n
        self.P = 10 * robot.n       # parameters of every link, followers included
        if coupled:
            from .coupled import CoupledCoordinates
            self.region = check_region(CoupledCoordinates(robot), region)  # type: ignore[arg-type]
        else:
            self.region = check_region(robot, region)
        self.volume = box_volume(self.region)
        self.h_target, self.c_target, self.g_target = h_target, c_target, g_target
        from ..model.robot import check_gravity
        self.gravity = robot.gravity if gravity is None else check_gravity(gravity)
        if coupled:   # the coupled index samples Pinocchio's regressor (linearity.index.coupled)
            asked = dynamics.engine if dynamics is not None else engine
            if asked not in (None, "auto", "regressor", "casadi"):
                raise UserError(f"{self.what} on coupled mimic joints uses Pinocchio's regressor, not the "
                                f"{asked} engine; give --engine regressor (or leave --engine out)")
            dynamics = dynamics if dynamics is not None and dynamics.engine == "regressor" else None
            engine = "regressor"
        self.dynamics = dynamics if dynamics is not None else build_dynamics(robot, engine)
        self._progress = progress
        #: refuse builds estimated above this many bytes (default: half the machine's memory)
        self.max_memory = max_memory

    def _check_build(self) -> None:
        """Refuse a build estimated to exceed the memory limit (:mod:`linearity.dynamics.guard`)."""
        from ..dynamics.guard import check_index_build
        check_index_build(self.robot, self.dynamics, self.max_memory)

    def _set_form(self, Qt: np.ndarray) -> None:
        """Store ``Q̃`` ((P+1)², already symmetric and cleaned) and its parts Q, b, c."""
        P = self.P
        self._Qt = Qt
        self.Q = Qt[:P, :P].copy()
        self.b = Qt[:P, P].copy()
        self.c = float(Qt[P, P])

    # ------------------------------------------------------------------ inputs
    @property
    def Qt(self) -> np.ndarray:
        """The augmented form ``Q̃ = [[Q, b], [bᵀ, c]]`` ((P+1)², P = 10N) with
        ``I = π̃ᵀQ̃π̃``, ``π̃ = [π, 1]``; positive semidefinite."""
        return np.block([[self.Q, self.b[:, None]], [self.b[None, :], np.array([[self.c]])]])

    def pi_tilde(self, pi=None) -> np.ndarray:
        """``π̃ = [π, 1]`` (P+1) for ``pi`` (default the robot's own), its size checked."""
        return self._pit(pi)

    def _pit(self, pi) -> np.ndarray:
        """``[π, 1]``: π finite, P entries (a one-line :class:`UserError` otherwise)."""
        pi = self.robot.pi if pi is None else finite_array(pi, "π")
        if pi.size != self.P:
            raise UserError(f"π has {pi.size} entries; {self.robot.name} needs {self.P}")
        return np.append(pi, 1.0)

    # ------------------------------------------------------------------ evaluation
    def value(self, pi=None) -> float:
        """The index at ``π`` (default: the robot's own parameters), clipped at 0."""
        p = self._pit(pi)
        return float(max(p @ self._Qt @ p, 0.0))

    def gradient(self, pi=None) -> np.ndarray:
        """∂I/∂π = 2(Qπ + b)."""
        p = self._pit(pi)
        return 2.0 * (self._Qt[:self.P] @ p)

    def value_and_gradient(self, pi) -> tuple[float, np.ndarray]:
        """``(I, ∂I/∂π)`` in one numpy call (~µs: π is checked for length and finiteness only)."""
        p = np.empty(self.P + 1)
        try:
            x = np.asarray(pi, dtype=float).reshape(-1)
        except (TypeError, ValueError):  # text, ragged lists: the error value() gives
            self._pit(pi)
            raise
        if x.size != self.P or not np.isfinite(x).all():
            self._pit(pi)           # the one-line error naming the problem
        p[:self.P] = x
        p[self.P] = 1.0
        v = self._Qt @ p
        return max(float(p @ v), 0.0), 2.0 * v[:self.P]

    def expression(self, pi) -> Any:
        """The index as a CasADi expression of ``pi`` (SX/MX, 10N) or of what ``pi`` depends on."""
        import casadi as ca
        return ca.bilin(ca.DM(self.Q), pi, pi) + 2 * ca.dot(ca.DM(self.b), pi) + self.c

    def function(self) -> Any:
        """``ca.Function(name, [pi], [value, grad])`` with the exact gradient."""
        import casadi as ca
        pi = ca.SX.sym("pi", self.P)
        Q = ca.DM(self.Q)
        b = ca.DM(self.b)
        Qp = ca.mtimes(Q, pi)
        le = ca.dot(pi, Qp) + 2 * ca.dot(b, pi) + self.c
        return ca.Function(self.name, [pi], [le, 2 * (Qp + b)], ["pi"], [self.name, "grad"])

    def contributions(self, pi=None) -> dict[str, np.ndarray]:
        """Every entry's share: ``{"H": N×N, "C": N×N(N+1)/2, "G": N}``, adding up to :meth:`value`."""
        raise NotImplementedError

    def _common_dict(self, contrib: dict[str, np.ndarray]) -> dict:
        """The JSON-ready fields both indices report (region, options, gravity, contributions)."""
        return {
            "model": self.robot.name,
            "volume": self.volume,
            "region": self.region.tolist(),
            "options": {"h_target": self.h_target, "c_target": self.c_target, "g_target": self.g_target},
            "gravity": self.gravity.tolist(),
            "engine": self.dynamics.engine,
            "contributions": {k: v.tolist() for k, v in contrib.items()},
            "totals": {k: float(v.sum()) for k, v in contrib.items()},
            "pairs": [[i + 1, j + 1] for i, j in pairs(self.n)],
        }
