"""Joint-space controllers: independent-joint PD and PID, computed torque, and a base class.

Conventions (report ch. 3, docs/method.md §6): the error is ``e = q_d − q`` and its rate
``ė = q̇_d − q̇`` (rad, rad/s; m, m/s for prismatic joints).

* :class:`PD`  (report Fig. 3.2): ``τ = Kp·e + Kv·ė`` per joint, gains in N·m/rad and
  N·m·s/rad (N/m, N·s/m for prismatic joints); the other joints act as disturbances.
* :class:`PID`: ``τ = Kp·e + Kv·ė + Ki·∫e dt``, Ki in N·m/(rad·s); the integral is an extra
  ODE state, integrated with the arm.
* :class:`LinearModelControl`: the same with the best constant-coefficient model
  ``τ = H̄(q̈_d + Kp·e + Kv·ė) + Ḡ`` (the means of H and G over the LE region).
* :class:`ComputedTorque` (report Fig. 3.1, model-based feed-forward plus PD):
  ``τ = Ĥ(q)(q̈_d + Kp·e + Kv·ė) + Ĉ(q)q̇² + Ĝ(q)``, with ``Ĥ, Ĉ, Ĝ`` from a model that may
  be deliberately wrong; here Kp (1/s²) and Kv (1/s) are acceleration-level gains, so that
  with the exact model each joint follows ``ë + Kv ė + Kp e = 0``.

Writing your own: subclass :class:`Controller` and implement ``torque``; if it needs
internal states (like an integrator), set ``n_states`` and implement ``state_rate``. The
simulator calls both at every right-hand-side evaluation with NumPy arrays of length N (and
``z`` of length ``n_states``), so keep them vectorised.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._util.errors import UserError
from .._util.inputs import per_joint
from .._util.pin import pin


class GainError(UserError):
    """Controller gains of the wrong count, negative, or not numbers."""


def check_gains(values, n: int, option: str) -> np.ndarray:
    """Validate gains: ``n`` finite numbers ≥ 0 (a single number is broadcast in the API).

    ``option`` names the source (e.g. ``--kp``) in the error message."""
    if isinstance(values, str):
        from ..model.robot import parse_number
        parts = [s.strip() for s in values.split(",")]
        if any(p == "" for p in parts):
            raise GainError(f"{option}: empty entry in '{values}'; give {n} comma-separated numbers")
        try:
            arr = np.array([parse_number(p, option) for p in parts], dtype=float)
        except UserError:
            bad = next(p for p in parts if not _is_number(p))
            raise GainError(f"{option}: '{bad}' is not a number; give {n} comma-separated gains") from None
        if arr.size != n:   # a string gives every gain: no broadcast
            raise GainError(f"{option} needs {n} comma-separated gains (one per joint), got {arr.size}")
        values = arr
    return per_joint(values, n, option, lower=0.0, error=GainError)


def _is_number(s: str) -> bool:
    from ..model.robot import parse_number
    try:
        parse_number(s)
        return True
    except UserError:
        return False


class Controller:
    """Base class of a joint-space controller.

    Attributes
    ----------
    n: number of joints.
    n_states: number of internal states integrated with the arm (0 for static laws).
    name: a short label for reports.
    """

    n_states: int = 0
    name: str = "controller"

    def __init__(self, n: int):
        self.n = int(n)

    def initial_state(self) -> np.ndarray:
        """Internal states at t = 0 (length ``n_states``)."""
        return np.zeros(self.n_states)

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, qd: np.ndarray, vd: np.ndarray,
               ad: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Actuator torques (N·m or N) at time ``t`` (s)."""
        raise NotImplementedError

    def state_rate(self, t: float, q: np.ndarray, v: np.ndarray, qd: np.ndarray, vd: np.ndarray,
                   ad: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Time derivative of the internal states (only called if ``n_states > 0``)."""
        return np.zeros(self.n_states)

    def describe(self) -> dict:
        return {"controller": self.name}


class PD(Controller):
    """Independent-joint PD: ``τ = Kp·e + Kv·ė`` (report Fig. 3.2)."""

    name = "pd"

    def __init__(self, kp, kv, n: int | None = None):
        n = int(n if n is not None else np.size(kp))
        super().__init__(n)
        self.kp = check_gains(kp, n, "kp")
        self.kv = check_gains(kv, n, "kv")

    def torque(self, t, q, v, qd, vd, ad, z):
        return self.kp * (qd - q) + self.kv * (vd - v)

    def describe(self) -> dict:
        return {"controller": self.name, "kp": self.kp.tolist(), "kv": self.kv.tolist()}


class PID(PD):
    """Independent-joint PID: ``τ = Kp·e + Kv·ė + Ki·∫₀ᵗ e dt``; the integral is ODE state."""

    name = "pid"

    def __init__(self, kp, kv, ki, n: int | None = None):
        super().__init__(kp, kv, n)
        self.ki = check_gains(ki, self.n, "ki")
        self.n_states = self.n

    def torque(self, t, q, v, qd, vd, ad, z):
        return self.kp * (qd - q) + self.kv * (vd - v) + self.ki * z

    def state_rate(self, t, q, v, qd, vd, ad, z):
        return qd - q

    def describe(self) -> dict:
        d = super().describe()
        d["ki"] = self.ki.tolist()
        return d


def scaled_model(robot, model_error) -> object:
    """A copy of ``robot`` whose link ``j`` parameters are multiplied by ``1 + f_j``.

    ``model_error`` is one fraction ``f`` for every link or one per link (e.g. 0.2 = the
    controller believes every link 20 % heavier, with the same centres of mass; the scaled
    links stay physically consistent as long as ``1 + f_j > 0``)."""
    f = np.asarray(model_error, dtype=float).reshape(-1)
    if f.size == 1:
        f = np.full(robot.n, float(f[0]))
    if f.size != robot.n or not np.isfinite(f).all():
        raise UserError(f"model error needs one fraction or {robot.n} (one per link), got {f.tolist()}")
    if (1 + f <= 0).any():
        raise UserError(f"model error fractions must be > -1 (a link cannot have negative mass), got {f.tolist()}")
    pi = robot.pi.reshape(robot.n, 10) * (1 + f)[:, None]
    return robot.with_pi(pi.reshape(-1), name=f"{robot.name} (model error {f.tolist()})")


class ComputedTorque(Controller):
    """Computed torque (inverse dynamics plus PD, report Fig. 3.1).

    ``τ = RNEA_model(q, q̇, q̈_d + Kp·e + Kv·ė)`` — one RNEA call. ``model`` is the robot the
    controller believes in (default: the simulated robot itself); ``model_error`` scales
    it (see :func:`scaled_model`). Gains are acceleration-level: Kp in 1/s², Kv in 1/s.
    ``gravity`` (base frame, m/s²) overrides the model's gravity.  When the believed robot
    carries actuators (``robot.actuators``) their armature is in the model and their friction
    is fed forward at the desired rate: ``+ Fv·q̇_d + Fc·sign(q̇_d) + offset``."""

    name = "computed-torque"

    def __init__(self, robot, kp, kv, model=None, model_error=None,
                 gravity: Sequence[float] | None = None):
        super().__init__(robot.n)
        self.kp = check_gains(kp, self.n, "kp")
        self.kv = check_gains(kv, self.n, "kv")
        believed = model if model is not None else robot
        if believed.n != robot.n:
            raise UserError(f"the controller's model has {believed.n} joints; the robot has {robot.n}")
        if model_error is not None and np.any(np.asarray(model_error, dtype=float) != 0):
            believed = scaled_model(believed, model_error)
        self.model_error = None if model_error is None else np.asarray(model_error, dtype=float).tolist()
        self._model = believed.model.copy()
        if gravity is not None:
            self._model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
        self._act = getattr(believed, "actuators", None)
        if self._act is not None:
            self._model.armature = np.asarray(self._act.armature, dtype=float).copy()
        self._data = self._model.createData()
        self._believed = believed
        self._springs = list(getattr(believed, "springs", None) or [])

    def torque(self, t, q, v, qd, vd, ad, z):
        a = ad + self.kp * (qd - q) + self.kv * (vd - v)
        tau = pin.rnea(self._model, self._data, q, v, a)
        if self._act is not None:
            tau = tau + self._act.friction_torque(vd)
        if self._springs:   # the model's springs are part of its G (RNEA has gravity only)
            from ..model.springs import spring_force
            tau = tau + spring_force(self._believed, self._springs, q)
        return tau

    def describe(self) -> dict:
        return {"controller": self.name, "kp": self.kp.tolist(), "kv": self.kv.tolist(),
                "model_error": self.model_error}


class LinearModelControl(Controller):
    """Model-based control with the best **constant-coefficient** model (the LE targets):
    ``τ = H̄ (q̈_d + Kp·e + Kv·ė) + Ḡ``, with ``H̄``, ``Ḡ`` the exact means of H(q) and G(q)
    over ``region`` (default: the joint limits, the LE region; :func:`region_means`).

    This is computed torque with a *linear* model: exact when the robot's LE is 0 (report
    eq. 2.51), and the more wrong the larger LE is — the report's argument for linear
    designs. Gains are acceleration-level (Kp 1/s², Kv 1/s) as in :class:`ComputedTorque`."""

    name = "linear-model"

    def __init__(self, robot, kp, kv, region=None, model=None):
        from .forward import region_means
        super().__init__(robot.n)
        self.kp = check_gains(kp, self.n, "kp")
        self.kv = check_gains(kv, self.n, "kv")
        self.H, self.G = region_means(model if model is not None else robot, region)

    def torque(self, t, q, v, qd, vd, ad, z):
        return self.H @ (ad + self.kp * (qd - q) + self.kv * (vd - v)) + self.G

    def describe(self) -> dict:
        return {"controller": self.name, "kp": self.kp.tolist(), "kv": self.kv.tolist(),
                "H_mean": self.H.tolist(), "G_mean": self.G.tolist()}


class ConstantInput(Controller):
    """Open loop: the same output ``u`` on every joint at all times (N·m in torque drive,
    volts in voltage drive: the report's constant-voltage experiment, ch. 4.2)."""

    name = "constant"

    def __init__(self, u, n: int | None = None):
        u = np.asarray(u, dtype=float).reshape(-1)
        n = u.size if n is None else n
        if u.size == 1:
            u = np.full(n, float(u[0]))
        if u.size != n or not np.isfinite(u).all():
            raise GainError(f"constant input needs {n} finite numbers, got {u.tolist()}")
        super().__init__(n)
        self.u = u

    def torque(self, t, q, v, qd, vd, ad, z):
        return self.u

    def describe(self) -> dict:
        return {"controller": self.name, "u": self.u.tolist()}


def make_controller(kind: str, robot, kp, kv, ki=None, model_error=None) -> Controller:
    """Controller by name: ``pd``, ``pid``, ``computed-torque`` or ``linear-model`` (gains as
    for the classes)."""
    kind = (kind or "pd").lower()
    if kind in ("pd", "pid", "linear-model") and model_error is not None:
        raise UserError("--model-error is only used by --controller computed-torque")
    if kind == "pd":
        if ki is not None:
            raise UserError("--ki is only used by --controller pid")
        return PD(kp, kv, robot.n)
    if kind == "pid":
        if ki is None:
            raise UserError("--controller pid needs --ki (integral gains, N·m/(rad·s))")
        return PID(kp, kv, ki, robot.n)
    if kind in ("computed-torque", "ct", "computed_torque"):
        if ki is not None:
            raise UserError("--ki is only used by --controller pid")
        return ComputedTorque(robot, kp, kv, model_error=model_error)
    if kind == "linear-model":
        if ki is not None:
            raise UserError("--ki is only used by --controller pid")
        return LinearModelControl(robot, kp, kv)
    raise UserError(f"unknown controller '{kind}'; choose pd, pid, computed-torque or linear-model")
