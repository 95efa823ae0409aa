"""Reference motions ``t ↦ (q_d, q̇_d, q̈_d)`` for the simulator.

* :class:`JointStep`: a step from home (q = 0, at rest) to fixed targets at t = 0, the
  report's test input (ch. 3: 30°, 45°, 60° on joints 1–3).
* :class:`JointTrajectory`: any joint path through waypoints (clamped cubic spline: zero
  rates at both ends) or from a callable.
* :class:`QuinticJoint`: a rest-to-rest quintic point-to-point motion in joint space.
* :func:`cartesian_point_to_point`: the tool point moves on a straight line with a quintic
  time law; positions are mapped to joint space by :func:`ik_position` (damped least
  squares over a Pinocchio frame, joint limits watched) and splined — the report's
  "Cartesian trajectory planning → inverse kinematics" pipeline (docs/method.md §6).

Units: rad (revolute) or m (prismatic), seconds; Cartesian positions in the base frame, m.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from .._util.errors import UserError
from .._util.pin import pin


class IKError(UserError):
    """Inverse kinematics found no solution (unreachable point or joint limits)."""


class Reference:
    """Base: ``ref(t) -> (q_d, q̇_d, q̈_d)``, each an array of N."""

    n: int

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def start(self) -> np.ndarray:
        """q_d(0)."""
        return self(0.0)[0]

    def step_size(self) -> np.ndarray:
        """Size of the commanded motion per joint (used for settling bands)."""
        return np.zeros(self.n)

    def describe(self) -> dict:
        return {"reference": type(self).__name__}


class JointStep(Reference):
    """Constant target ``q_target`` (a step at t = 0 from ``q_home``, default 0)."""

    def __init__(self, q_target: ArrayLike, q_home: ArrayLike | None = None):
        self.q_target = np.asarray(q_target, dtype=float).reshape(-1)
        self.n = self.q_target.size
        self.q_home = np.zeros(self.n) if q_home is None else np.asarray(q_home, dtype=float).reshape(-1)
        self._z = np.zeros(self.n)

    def __call__(self, t):
        return self.q_target, self._z, self._z

    def start(self):
        return self.q_home

    def step_size(self):
        return self.q_target - self.q_home

    def describe(self):
        return {"reference": "step", "q_home": self.q_home.tolist(), "q_target": self.q_target.tolist()}


class QuinticJoint(Reference):
    """Rest-to-rest quintic from ``q0`` to ``q1`` in ``duration`` s (then holds ``q1``)."""

    def __init__(self, q0: ArrayLike, q1: ArrayLike, duration: float, t0: float = 0.0):
        self.q0 = np.asarray(q0, dtype=float).reshape(-1)
        self.q1 = np.asarray(q1, dtype=float).reshape(-1)
        if duration <= 0:
            raise UserError(f"trajectory duration must be > 0 s, got {duration}")
        self.T, self.t0, self.n = float(duration), float(t0), self.q0.size

    def __call__(self, t):
        s, sd, sdd = quintic(t - self.t0, self.T)
        d = self.q1 - self.q0
        return self.q0 + s * d, sd * d, sdd * d

    def step_size(self):
        return self.q1 - self.q0

    def describe(self):
        return {"reference": "quintic", "q0": self.q0.tolist(), "q1": self.q1.tolist(), "duration": self.T}


def quintic(t: float, T: float) -> tuple[float, float, float]:
    """Time law s(t) = 10τ³ − 15τ⁴ + 6τ⁵ (τ = t/T, clipped to [0, 1]) and its derivatives."""
    if t <= 0:
        return 0.0, 0.0, 0.0
    if t >= T:
        return 1.0, 0.0, 0.0
    x = t / T
    s = x ** 3 * (10 - 15 * x + 6 * x * x)
    sd = 30 * x * x * (1 - x) ** 2 / T
    sdd = 60 * x * (1 - x) * (1 - 2 * x) / T ** 2
    return s, sd, sdd


class JointTrajectory(Reference):
    """A joint path through waypoints ``(times, Q)`` (clamped cubic spline, rest at both
    ends; held after the last time), or from a callable ``f(t) -> (q, q̇, q̈)``."""

    def __init__(self, times: ArrayLike | None = None, Q: np.ndarray | None = None,
                 func: Callable[[float], tuple] | None = None, n: int | None = None):
        #: how a Cartesian path was made (set by :func:`cartesian_point_to_point`), else None
        self.cartesian: dict | None = None
        if func is not None:
            self._f = func
            q0 = np.asarray(func(0.0)[0], dtype=float)
            self.n = q0.size if n is None else n
            self._spline = None
            return
        from scipy.interpolate import CubicSpline
        times = np.asarray(times, dtype=float).reshape(-1)
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[0] != times.size or times.size < 2:
            raise UserError("a joint trajectory needs at least 2 waypoints: times (K) and Q (K×N)")
        if np.any(np.diff(times) <= 0):
            raise UserError("trajectory waypoint times must increase strictly")
        self.times, self.Q, self.n = times, Q, Q.shape[1]
        self._spline = CubicSpline(times, Q, axis=0, bc_type="clamped")
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)

    def __call__(self, t):
        if self._spline is None:
            q, v, a = self._f(t)
            return np.asarray(q, float), np.asarray(v, float), np.asarray(a, float)
        if t >= self.times[-1]:
            return self.Q[-1], np.zeros(self.n), np.zeros(self.n)
        if t <= self.times[0]:
            return self.Q[0], np.zeros(self.n), np.zeros(self.n)
        return self._spline(t), self._d1(t), self._d2(t)

    def step_size(self):
        if self._spline is None:
            return np.zeros(self.n)
        return self.Q[-1] - self.Q[0]

    def describe(self):
        if self._spline is None:
            return {"reference": "trajectory (callable)"}
        return {"reference": "trajectory", "times": self.times.tolist(), "waypoints": self.Q.tolist()}


# --------------------------------------------------------------------------- inverse kinematics
def tool_frame(robot, frame: str | None = None) -> int:
    """Frame id of the tool point: ``frame`` if given, else the first of ``tool``, ``tcp``,
    ``ee``, ``end_effector`` that exists, else the last joint's link frame."""
    model = robot.model
    names = [f.name for f in model.frames]
    if frame is not None:
        if frame not in names:
            raise UserError(f"frame '{frame}' not in {robot.name}; frames: {', '.join(names)}")
        return model.getFrameId(frame)
    for cand in ("tool", "tcp", "ee", "end_effector", "tool0"):
        if cand in names:
            return model.getFrameId(cand)
    return model.getFrameId(robot.link_names[-1])


def tool_position(robot, q: np.ndarray, frame_id: int, offset: ArrayLike = (0, 0, 0),
                  data=None) -> np.ndarray:
    """Base-frame position (m) of the point ``offset`` (m, in the frame) of frame ``frame_id``."""
    data = data or robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    M = data.oMf[frame_id]
    return M.translation + M.rotation @ np.asarray(offset, dtype=float)


def ik_position(robot, target: ArrayLike, q0: ArrayLike | None = None,
                frame: str | int | None = None, offset: ArrayLike = (0, 0, 0),
                tol: float = 1e-9, max_iter: int = 200, damping: float = 1e-4,
                respect_limits: bool = True) -> np.ndarray:
    """Position inverse kinematics by damped least squares (Levenberg–Marquardt).

    Solves ``p(q) = target`` (base frame, m) for the point ``offset`` of ``frame``, starting
    at ``q0`` (default 0), clamping to the joint limits when ``respect_limits``. Works for
    any arm; for the 3-link ODTÜ-ASELSAN the position fixes all three joints. Raises
    :class:`IKError` naming the target if no solution within ``tol`` (m) is found."""
    model = robot.model
    data = model.createData()
    fid = frame if isinstance(frame, (int, np.integer)) else tool_frame(robot, frame)
    target = np.asarray(target, dtype=float).reshape(3)
    offset = np.asarray(offset, dtype=float).reshape(3)
    q = np.zeros(robot.n) if q0 is None else np.array(q0, dtype=float)
    lo, hi = robot.lower, robot.upper
    lam = damping
    err_norm = np.inf
    for _ in range(max_iter):
        pin.framesForwardKinematics(model, data, q)
        M = data.oMf[fid]
        p = M.translation + M.rotation @ offset
        err = target - p
        err_norm = float(np.linalg.norm(err))
        if err_norm < tol:
            return q
        pin.computeJointJacobians(model, data, q)
        J6 = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        r = M.rotation @ offset
        J = J6[:3] - np.cross(r, J6[3:].T).T   # velocity of the offset point: v + ω × r
        JJt = J @ J.T
        dq = J.T @ np.linalg.solve(JJt + lam * np.eye(3), err)
        q_new = q + dq
        if respect_limits:
            q_new = np.clip(q_new, lo, hi)
        pin.framesForwardKinematics(model, data, q_new)
        Mn = data.oMf[fid]
        new_norm = float(np.linalg.norm(target - (Mn.translation + Mn.rotation @ offset)))
        if new_norm < err_norm:
            q, lam = q_new, max(lam / 3, 1e-12)
        else:
            lam *= 10
            if lam > 1e6:
                break
    raise IKError(f"inverse kinematics: point {target.tolist()} m not reached by frame "
                  f"'{model.frames[fid].name}' (closest {err_norm:.3g} m away"
                  + (", within the joint limits" if respect_limits else "") + "); "
                  "choose a reachable point or another start")


def cartesian_point_to_point(robot, p_start: ArrayLike, p_end: ArrayLike,
                             duration: float, q_start: ArrayLike | None = None,
                             frame: str | None = None, offset: ArrayLike = (0, 0, 0),
                             samples: int = 101, respect_limits: bool = True) -> JointTrajectory:
    """Straight line of the tool point from ``p_start`` to ``p_end`` (base frame, m) with a
    quintic time law over ``duration`` s, through IK at ``samples`` points (each solve
    warm-started at the previous one), then a clamped cubic spline in joint space.

    ``q_start`` seeds the first IK solve (choose the branch, e.g. elbow up)."""
    p0 = np.asarray(p_start, dtype=float).reshape(3)
    p1 = np.asarray(p_end, dtype=float).reshape(3)
    fid = tool_frame(robot, frame)
    times = np.linspace(0.0, float(duration), int(samples))
    Q = np.zeros((times.size, robot.n))
    q = None if q_start is None else np.asarray(q_start, dtype=float)
    for k, t in enumerate(times):
        s = quintic(t, duration)[0]
        q = ik_position(robot, p0 + s * (p1 - p0), q0=q, frame=fid, offset=offset,
                        respect_limits=respect_limits)
        if k and np.max(np.abs(q - Q[k - 1])) > 0.5:
            raise IKError(f"inverse kinematics jumped to another branch at t = {t:.3g} s "
                          "(joint step > 0.5 rad between samples); use more samples or another path")
        Q[k] = q
    traj = JointTrajectory(times, Q)
    traj.cartesian = {"p_start": p0.tolist(), "p_end": p1.tolist(), "frame": robot.model.frames[fid].name,
                      "offset": np.asarray(offset, float).tolist()}
    return traj
