"""Forward dynamics of a :class:`~linearity.model.robot.Robot` through Pinocchio's ABA.

The equations of motion are the report's ``H(q) q̈ + C(q) q̇² + G(q) = τ`` (docs/method.md §3,
report eq. 3.x / 2.x); the simulator never forms H, C, G: it asks Pinocchio's articulated-
body algorithm (ABA) for ``q̈ = H⁻¹(τ − C q̇² − G)`` once per right-hand-side evaluation.

Units: joint positions rad (revolute) or m (prismatic), rates rad/s or m/s, torques N·m or
N; gravity is the robot's base-frame vector (m/s²). Springs on the robot (``robot.springs``)
enter as an extra joint torque ``−∂U_spring/∂q`` (:func:`linearity.model.springs.spring_force`).

Actuators (``robot.actuators``, :mod:`linearity.model.actuators`): the reflected rotor inertia
``I_r·G²`` is Pinocchio's ``model.armature`` (on H's diagonal, inside ABA, CRBA and RNEA);
friction is a generalised force with an event-based stick phase
(:mod:`linearity.simulation.friction`).  Drive modes: ``"torque"`` (the controller's output is
the joint torque, N·m) or ``"voltage"`` (it is the motor terminal voltage V and the joint torque
is ``G·kt·(V − ke·G·q̇)/R``).  ``saturate`` clips the joint torque at the URDF effort limits.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._util.errors import UserError
from .._util.pin import pin, symmetric

DRIVES = ("torque", "voltage")


class SingularInertiaError(UserError):
    """The joint-space inertia matrix H(q) is singular (e.g. a massless last link)."""


class ForwardDynamics:
    """``q̈ = ABA(q, q̇, τ)`` for one robot, with a private Pinocchio ``Data``.

    Parameters
    ----------
    robot: the robot (its ``model`` carries the inertias and gravity).
    gravity: optional base-frame gravity (m/s²) overriding the robot's.
    """

    def __init__(self, robot, gravity: ArrayLike | None = None, actuators=None,
                 drive: str = "torque", saturate: bool = False):
        from ..model.actuators import for_robot
        from .friction import FrictionModel
        self.robot = robot
        self.model = robot.model.copy()
        if gravity is not None:
            from ..model.robot import check_gravity
            self.model.gravity = pin.Motion(check_gravity(gravity), np.zeros(3))
        self.act = actuators if actuators is not None else for_robot(robot)
        if self.act.n != robot.n:
            raise UserError(f"actuators for {self.act.n} joints; {robot.name} has {robot.n}")
        self.model.armature = np.asarray(self.act.armature, dtype=float).copy()
        self.data = self.model.createData()
        self.n = int(self.model.nv)
        self._springs = list(getattr(robot, "springs", None) or [])
        self.friction = FrictionModel(self.model, self.data, self.act.Fv, self.act.Fc, self.act.offset)
        if drive not in DRIVES:
            raise UserError(f"unknown drive '{drive}'; choose {' or '.join(DRIVES)}")
        self.drive = drive
        if drive == "voltage":
            self.act.require_motor()
        self.saturate = bool(saturate)
        self.effort = np.array(self.model.effortLimit, dtype=float).copy()
        if self.saturate:
            for k in range(self.n):
                if not (np.isfinite(self.effort[k]) and self.effort[k] > 0):
                    raise UserError(f"--saturate: joint {k + 1} '{robot.joint_names[k]}' has no effort "
                                    f"limit in the URDF (effort = {self.effort[k]:g}); give "
                                    "<limit effort=...> or run without --saturate")

    def joint_torque(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Joint torque (N·m or N) of the actuators for the controller output ``u``: ``u``
        itself (torque drive) or the DC motors' torque at voltage ``u`` (V); clipped at the
        effort limits with ``saturate``."""
        tau = self.act.motor_torque(u, v) if self.drive == "voltage" else u
        if self.saturate:
            tau = np.clip(tau, -self.effort, self.effort)
        return tau

    def accel(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, s: np.ndarray) -> np.ndarray:
        """q̈ for joint torques ``tau`` with friction in Coulomb modes ``s`` (see
        :mod:`.friction`; springs added)."""
        if self._springs:
            tau = tau + self.spring_torque(q)
        return self.friction.acceleration(q, v, tau, s)

    # ----------------------------------------------------------------- core
    def spring_torque(self, q: np.ndarray) -> np.ndarray:
        """Joint torques of the robot's springs (−∂U/∂q), zero without springs."""
        if not self._springs:
            return np.zeros(self.n)
        from ..model.springs import spring_force
        return -np.asarray(spring_force(self.robot, self._springs, q), dtype=float)

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations q̈ (rad/s² or m/s²) for joint torques ``tau``, friction slipping
        with sign(q̇) (the stick phase needs the simulator's modes): one ABA call."""
        return self.accel(q, v, tau, np.sign(v))

    def inverse(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Joint torques τ = H q̈ + C q̇² + G + I_a q̈ + τ_f (minus spring torques), slipping
        friction: one RNEA call."""
        tau = np.array(pin.rnea(self.model, self.data, q, v, a)) + self.act.friction_torque(v)
        if self._springs:
            tau -= self.spring_torque(q)
        return tau

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """H(q) (N×N, symmetric) from CRBA."""
        return symmetric(pin.crba(self.model, self.data, q))

    def check_regular(self, q: np.ndarray) -> None:
        """Raise :class:`SingularInertiaError` if H(q) is (numerically) singular."""
        M = self.mass_matrix(q)
        if not np.isfinite(M).all():
            raise SingularInertiaError(
                f"{self.robot.name}: the inertia matrix H(q) is not finite — a link's inertial "
                "parameters are undefined (e.g. a zero mass with a centre of mass)")
        w = np.linalg.eigvalsh(M)
        scale = max(float(np.max(np.abs(w))), 1e-300)
        if not np.isfinite(w).all() or w[0] <= 1e-12 * scale:
            k = int(np.argmin(np.abs(np.diag(M))))
            raise SingularInertiaError(
                f"{self.robot.name}: the inertia matrix H(q) is singular (smallest eigenvalue "
                f"{w[0]:.3g}, joint {k + 1} '{self.robot.joint_names[k]}' has H_kk = {M[k, k]:.3g}); "
                "a link without mass and inertia cannot be simulated — give it some")

    # ----------------------------------------------------------------- energies (tests)
    def kinetic_energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """½ q̇ᵀ H(q) q̇ (J)."""
        return float(pin.computeKineticEnergy(self.model, self.data, q, v))

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy (J), zero at the base origin level."""
        return float(pin.computePotentialEnergy(self.model, self.data, q))


# ----------------------------------------------------------------------- region means
def region_means(robot, region=None) -> tuple[np.ndarray, np.ndarray]:
    """Exact means ``(H̄, Ḡ)`` over the LE region; see :func:`linearity.index.le.region_means`."""
    from ..index.le import region_means as _means
    return _means(robot, region)
