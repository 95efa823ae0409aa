"""The simulator: integrate arm + controller + performance index with SciPy's ``solve_ivp``.

State vector ``x = [q (N), q̇ (N), z (controller states), J (N)]`` with
``J̇_i = e_i² = (q_d,i − q_i)²``, so the performance index of the report (eq. 3.1, docs/method.md
§6), ``PI = Σ_i ∫₀ᵀ e_i(t)² dt`` (rad²·s; m²·s for prismatic joints), is integrated with the
state to the solver's accuracy, not summed from samples. The report integrated to ∞; here the
upper limit is the run time ``T`` (the report used 5 s).

LSODA (the successor of the LSODE the report used) is the default; every ``solve_ivp`` method
(RK45, RK23, DOP853, Radau, BDF, LSODA) can be chosen, with the user's ``rtol``/``atol``.

Joint limits (``robot.lower/upper``, the default LE region) are watched with solver events:
by default every excursion is recorded (joint, entry time, worst value, limit, exit time);
with ``stop_at_limits=True`` the first crossing ends the run with a message naming the joint
and the time.

Actuators (``robot.actuators``): armature, friction with an event-based stick phase (the run is
integrated in segments between Coulomb mode changes, :mod:`linearity.simulation.friction`),
``drive="voltage"`` (DC motors, the controller's output in volts) and ``saturate`` (URDF effort
limits); see ``docs/actuators.md``.

Work bounds (``docs/simulate.md``): before starting, the output grid (``t_final/dt`` samples)
and the step targets are checked against :data:`MAX_OUTPUT_SAMPLES` and :data:`MAX_STEP_TURNS`
(``force=True`` lifts these); while running, right-hand-side evaluations are counted and the
run stops at ``max_evaluations`` with a message naming the likely cause (the smallest time
constant of the PD loop, or the stick–slip mode changes).
"""
from __future__ import annotations

import time as _time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._util.errors import UserError
from .._util.result import Result
from .controllers import Controller
from .forward import ForwardDynamics
from .references import JointStep, Reference

METHODS = ("LSODA", "RK45", "RK23", "DOP853", "Radau", "BDF")

#: A joint counts as past its limit only beyond this margin (rad or m), so that starting
#: exactly on a limit (ODTÜ-ASELSAN's θ1 = 0 at home) is not a violation.
LIMIT_TOL = 1e-9

#: Largest number of output samples (``t_final/dt + 1``) accepted without ``force``.
MAX_OUTPUT_SAMPLES = 1_000_000
#: Largest revolute step target (turns) and prismatic one (m) accepted without ``force``.
MAX_STEP_TURNS = 100.0
MAX_STEP_METRES = 1000.0
#: Default budget of right-hand-side evaluations per run.
MAX_EVALUATIONS = 300_000
#: Default budget of Coulomb stick/slip mode changes per run.
MAX_MODE_CHANGES = 10_000


class WorkLimitError(UserError):
    """A run that would exceed a documented work cap, or ran out of its evaluation budget."""


class _Budget(Exception):
    """Raised inside the right-hand side when the evaluation budget is spent."""


@dataclass
class SimResult(Result):
    """Outcome of :func:`simulate`. Arrays are sampled every ``dt`` (rows = times)."""

    text_renderer = "linearity.present.text:simulation_text"

    robot: str
    joint_names: list[str]
    joint_types: list[str]
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    q_des: np.ndarray
    e: np.ndarray
    e_dot: np.ndarray
    tau: np.ndarray
    PI: float
    ise: np.ndarray
    final_error: np.ndarray
    settling_time: list
    limit_violations: list[dict]
    stopped: str | None
    t_final: float
    controller: dict
    reference: dict
    solver: dict = field(default_factory=dict)
    wall_time: float = 0.0
    #: voltage drive: per joint ``final_rate`` (rad/s, m/s), ``peak_current`` (A, the largest in
    #: magnitude, signed), ``stalled`` (not turning at the end under a voltage); None otherwise
    motor: dict | None = None
    #: ``(t_start, t_end, Coulomb modes)`` of each integration segment (one without Coulomb friction).
    segments: list = field(default_factory=list, repr=False)
    #: ``ts ↦ dict(t, q, v, a, q_des, e, e_dot, tau)`` from the solver's dense output.
    sampler: Callable[[np.ndarray], dict] | None = field(default=None, repr=False, compare=False)

    def resample(self, dt: float) -> SimResult:
        """The same run sampled every ``dt`` s (from the dense output, no re-integration)."""
        import copy
        if self.sampler is None:
            raise UserError("this result has no dense output to resample")
        ts = _grid(self.t_final, dt)
        out = copy.copy(self)
        for k, v in self.sampler(ts).items():
            setattr(out, k, v)
        return out

    def to_dict(self) -> dict:
        """JSON-ready summary (SI units: rad, rad/s, N·m; PI in rad²·s)."""
        return {
            "robot": self.robot,
            "PI": float(self.PI),
            "ise": self.ise.tolist(),
            "final_error": self.final_error.tolist(),
            "final_q": self.q[-1].tolist(),
            "settling_time": self.settling_time,
            "limit_violations": self.limit_violations,
            "stopped": self.stopped,
            "t_final": self.t_final,
            "controller": self.controller,
            "reference": self.reference,
            "solver": self.solver,
            "wall_time_s": self.wall_time,
            "motor": self.motor,
        }



def simulate(robot, controller: Controller, reference: Reference | ArrayLike,
             t_final: float = 5.0, dt: float = 0.1, method: str = "LSODA",
             rtol: float = 1e-6, atol: float = 1e-8, stop_at_limits: bool = False,
             q0: ArrayLike | None = None, v0: ArrayLike | None = None,
             watch_limits: bool = True, settle_band: float = 0.02,
             max_step: float = np.inf, gravity: ArrayLike | None = None,
             actuators=None, drive: str = "torque", saturate: bool = False,
             max_evaluations: int = MAX_EVALUATIONS, max_mode_changes: int = MAX_MODE_CHANGES,
             force: bool = False) -> SimResult:
    """Simulate ``robot`` under ``controller`` following ``reference`` for ``t_final`` s.

    ``reference``: a :class:`Reference` or a vector of step targets (rad/m) from home.
    ``q0``/``v0``: initial state (default ``reference.start()`` — home, q = 0 — at rest).
    ``dt``: output interval (s) of the sampled arrays (the report printed every 0.1 s).
    ``settle_band``: settling band as a fraction of each joint's commanded motion (2 %).
    ``actuators``: default ``robot.actuators``; ``drive``: ``"torque"`` or ``"voltage"``;
    ``saturate``: clip joint torques at the URDF effort limits; ``max_evaluations``,
    ``max_mode_changes``, ``force``: the work bounds (module docstring).

    Steps: check the inputs and the work caps, build the state layout and right-hand side,
    the joint-limit events, integrate (in segments between friction mode changes), then derive
    the sampled arrays, settling times and limit excursions.
    """
    t0_wall = _time.perf_counter()
    robot.recheck("simulate")
    if getattr(robot, "coupling", None) is not None:
        robot.require_uncoupled("simulation")
    reference = _check_inputs(robot, controller, reference, method, t_final, dt, rtol, atol)
    if not (isinstance(max_step, (int, float)) and not isinstance(max_step, bool) and max_step > 0):
        raise UserError(f"max_step must be a positive number of seconds (or inf), got {max_step!r}")
    if gravity is not None:
        from ..model.robot import check_gravity
        gravity = check_gravity(gravity)
    _check_work(robot, reference, t_final, dt, force)
    fd = ForwardDynamics(robot, gravity=gravity, actuators=actuators, drive=drive, saturate=saturate)
    lay = _layout(robot, controller, reference, fd, q0, v0)
    counter = [0, int(max_evaluations)]
    rhs = _make_rhs(lay, reference, controller, fd, counter)
    events, initial_out = _limit_events(robot, lay.q0, watch_limits, stop_at_limits)
    try:
        sol = _integrate(lay, rhs, fd, reference, controller, events, float(t_final), method,
                         rtol, atol, max_step, int(max_mode_changes))
    except _Budget:
        raise WorkLimitError(_budget_message(robot, controller, fd, lay, counter, t_final, drive)) from None
    if sol.status == -1:
        raise UserError(f"integration failed at t = {sol.t[-1]:.6g} s ({sol.message}); "
                        "try a smaller --rtol/--atol or another --method")
    t_end = float(sol.t[-1])
    stopped = _stop_message(robot, sol, events) if sol.status == 1 else None
    sampler = _make_sampler(lay, sol, reference, controller, fd, t_end)
    S = sampler(_grid(t_end, dt))
    ise = np.array(sol.y[lay.ij, -1])
    settling = _settling_times(sol.sol, lay, reference, t_end, settle_band)
    motor = _motor_summary(sol, lay, reference, controller, fd, t_end)
    violations = (_limit_violations(robot, sol, events, initial_out, stopped, t_end)
                  if watch_limits else [])
    return SimResult(
        robot=robot.name, joint_names=list(robot.joint_names), joint_types=list(robot.joint_types),
        **S, PI=float(ise.sum()), ise=ise, final_error=S["e"][-1].copy(), settling_time=settling,
        limit_violations=violations, stopped=stopped, t_final=t_end,
        controller=controller.describe(), reference=reference.describe(),
        solver={"method": method, "rtol": rtol, "atol": atol, "nfev": int(sol.nfev),
                "njev": int(sol.njev), "status": int(sol.status), "message": str(sol.message),
                "segments": len(sol.segments), "mode_changes": len(sol.segments) - 1,
                "drive": drive, "saturate": bool(saturate),
                "stuck_at_end": [int(k) + 1 for k in np.flatnonzero(
                    (sol.segments[-1][2] == 0) & (fd.act.Fc > 0))],
                "friction": "stick-slip events" if fd.friction.hybrid else
                            ("viscous/offset" if fd.act.has_friction else "none")},
        wall_time=_time.perf_counter() - t0_wall, sampler=sampler, motor=motor,
        segments=[(a, b, m.tolist()) for a, b, m in sol.segments])


def _check_work(robot, reference, t_final: float, dt: float, force: bool) -> None:
    """Refuse runs past the documented caps unless ``force`` (module docstring)."""
    if force:
        return
    samples = t_final / dt + 1
    if samples > MAX_OUTPUT_SAMPLES:
        cols = 7 * robot.n + 1
        gb = samples * cols * 8 / 1e9
        raise WorkLimitError(f"--duration {t_final:g} s at --dt {dt:g} s gives {samples:.3g} output samples "
                             f"(about {gb:.3g} GB); the cap is {MAX_OUTPUT_SAMPLES:g} samples: raise --dt, "
                             "shorten --duration, or pass --force")
    step = np.asarray(reference.step_size(), dtype=float)
    for k in range(robot.n):
        rev = robot.joint_types[k] == "revolute"
        cap = MAX_STEP_TURNS * 2 * np.pi if rev else MAX_STEP_METRES
        if not abs(step[k]) <= cap:
            shown = f"{np.degrees(step[k]):.3g} deg" if rev else f"{step[k]:.3g} m"
            lim = f"{MAX_STEP_TURNS:g} turns" if rev else f"{MAX_STEP_METRES:g} m"
            raise WorkLimitError(f"--step on joint {k + 1} '{robot.joint_names[k]}' is {shown}, past the "
                                 f"cap of {lim}; give a smaller step or pass --force")


def _budget_message(robot, controller, fd, lay, counter, t_final, drive) -> str:
    """Why the evaluation budget ran out: the fastest time constant of the loop, if short."""
    t_reached = counter[2] if len(counter) > 2 else float("nan")
    msg = (f"the integrator used its budget of {counter[1]:g} right-hand-side evaluations by "
           f"t = {t_reached:.4g} s of --duration {t_final:g} s")
    H = fd.mass_matrix(lay.q0)
    d = np.maximum(np.diag(H), 1e-300)
    kp = np.asarray(getattr(controller, "kp", np.zeros(robot.n)), dtype=float) * np.ones(robot.n)
    kv = np.asarray(getattr(controller, "kv", np.zeros(robot.n)), dtype=float) * np.ones(robot.n)
    if controller.name in ("computed-torque", "linear-model"):
        d = np.ones(robot.n)   # acceleration-level gains
    with np.errstate(divide="ignore", invalid="ignore"):
        tc = np.minimum(np.where(kp > 0, np.sqrt(d / kp), np.inf), np.where(kv > 0, d / kv, np.inf))
    if drive == "voltage":
        act = fd.act
        damp = act.gear ** 2 * act.kt * act.ke / act.R
        tc = np.minimum(tc, np.where(damp > 0, d / damp, np.inf))
    k = int(np.argmin(tc))
    if np.isfinite(tc[k]) and tc[k] < 1e-3 * t_final:
        which = "Kp" if kp[k] > 0 and np.isclose(tc[k], np.sqrt(d[k] / kp[k])) else "Kv"
        gain = kp[k] if which == "Kp" else kv[k]
        msg += (f"; stiff: {which} {gain:.3g} on joint {k + 1} '{robot.joint_names[k]}' gives a time "
                f"constant of {tc[k]:.2g} s; lower the gain, use --method Radau or BDF, or raise "
                "--max-evaluations")
    else:
        msg += "; shorten --duration, loosen --rtol/--atol, or raise --max-evaluations"
    return msg


# ----------------------------------------------------------------------- the steps
def _check_inputs(robot, controller, reference, method, t_final, dt, rtol, atol) -> Reference:
    """The reference as a :class:`Reference`; a :class:`UserError` for mismatched sizes, an
    unknown method or non-positive times and tolerances."""
    if not isinstance(reference, Reference):
        reference = JointStep(robot.check_q(reference, "step"))
    n = robot.n
    if reference.n != n or controller.n != n:
        raise UserError(f"reference ({reference.n}) and controller ({controller.n}) must match "
                        f"the robot's {n} joints")
    if method not in METHODS:
        raise UserError(f"unknown integration method '{method}'; choose one of {', '.join(METHODS)}")
    for nm, val in (("--duration", t_final), ("--dt", dt), ("--rtol", rtol), ("--atol", atol)):
        if not (np.isfinite(val) and val > 0):
            raise UserError(f"{nm} must be a positive number, got {val}")
    if rtol >= 1:
        raise UserError(f"--rtol must be below 1 (a relative tolerance), got {rtol:g}")
    return reference


@dataclass
class _Layout:
    """Where the parts of the state ``x = [q, q̇, z, J]`` live, and the initial state."""

    n: int
    nz: int
    q0: np.ndarray
    x0: np.ndarray
    iq: slice
    iv: slice
    iz: slice
    ij: slice


def _layout(robot, controller, reference, fd, q0, v0) -> _Layout:
    """The state layout and ``x0`` (home at rest unless ``q0``/``v0``); H(q0) must be regular."""
    n = robot.n
    if q0 is None:
        q0 = reference.start()
        _warn_if_outside(robot, q0)
    else:
        q0 = robot.check_q(q0, "q0")
    v0 = np.zeros(n) if v0 is None else robot.check_q(v0, "v0")
    fd.check_regular(q0)
    nz = controller.n_states
    x0 = np.concatenate([q0, v0, controller.initial_state(), np.zeros(n)])
    return _Layout(n, nz, q0, x0, slice(0, n), slice(n, 2 * n), slice(2 * n, 2 * n + nz),
                   slice(2 * n + nz, 3 * n + nz))


def _warn_if_outside(robot, q0: np.ndarray) -> None:
    """A warning when the default start (home) is outside the joint limits, naming the joints
    and the nearest valid pose (home clipped into the limits)."""
    lo, hi = np.asarray(robot.lower, float), np.asarray(robot.upper, float)
    out = np.flatnonzero((q0 < lo - LIMIT_TOL) | (q0 > hi + LIMIT_TOL))
    if out.size:
        near = np.clip(q0, lo, hi)
        names = ", ".join(f"{k + 1} '{robot.joint_names[k]}' [{lo[k]:.4g}, {hi[k]:.4g}]" for k in out)
        warnings.warn(f"{robot.name}: the start (home, q = 0) is outside the limits of joint(s) {names}; "
                      f"the nearest valid pose is q0 = {','.join(f'{v:.6g}' for v in near)} "
                      "(--q0, or q0= in simulate())", UserWarning, stacklevel=4)


def _make_rhs(lay: _Layout, ref, controller, fd, counter):
    """``ẋ = f(t, x; s)``: q̇, q̈ (ABA of the joint torque of the controller's output, friction
    in Coulomb modes ``s``), ż, and ``J̇ = e²``; counts evaluations against ``counter``."""
    iq, iv, iz, ij, nz = lay.iq, lay.iv, lay.iz, lay.ij, lay.nz
    out = np.empty_like(lay.x0)
    ctrl_tau, ctrl_rate, accel, jt = controller.torque, controller.state_rate, fd.accel, fd.joint_torque

    def rhs(t, x, s):
        counter[0] += 1
        if counter[0] > counter[1]:
            counter.append(float(t))
            raise _Budget
        q, v, z = x[iq], x[iv], x[iz]
        qd, vd, ad = ref(t)
        a = accel(q, v, jt(ctrl_tau(t, q, v, qd, vd, ad, z), v), s)
        e = qd - q
        out[iq] = v
        out[iv] = a
        if nz:
            out[iz] = ctrl_rate(t, q, v, qd, vd, ad, z)
        out[ij] = e * e
        return out.copy()
    return rhs


@dataclass
class _Event:
    """One solver event: ``fun(t, y)`` crosses zero; ``terminal`` and ``direction`` as
    :func:`scipy.integrate.solve_ivp` reads them, and the ``joint`` (0-based) and limit
    ``side`` ("lower"/"upper", "" for a friction mode change) it belongs to."""
    fun: Callable[[float, np.ndarray], float]
    terminal: bool
    direction: int
    joint: int
    side: str = ""

    def __call__(self, t: float, y: np.ndarray) -> float:
        return self.fun(t, y)


class _Solution:
    """The segments of a run glued together: ``t``, ``y`` (last column = final state),
    ``sol`` (dense output over the whole run), ``t_events`` per limit event, ``status``,
    ``message``, ``nfev``, ``njev``; ``segments``: (t0, t1, modes) per segment."""

    def __init__(self):
        self.segments: list[tuple[float, float, np.ndarray]] = []
        self._dense: list = []
        self.t_events: list[np.ndarray] = []
        self.nfev = self.njev = 0
        self.status, self.message = 0, ""
        self.t: np.ndarray = np.empty(0)
        self.y: np.ndarray = np.empty((0, 0))

    def add(self, sol, modes, n_limit_events: int) -> None:
        first = not self.segments
        self.segments.append((float(sol.t[0]), float(sol.t[-1]), modes.copy()))
        self._dense.append(sol.sol)
        te = list(sol.t_events[:n_limit_events]) if sol.t_events is not None else []
        if first:
            self.t_events = [np.asarray(x) for x in te]
        else:
            self.t_events = [np.concatenate([a, np.asarray(b)]) for a, b in zip(self.t_events, te)]
        self.nfev += int(sol.nfev)
        self.njev += int(sol.njev)
        self.t = sol.t if first else np.concatenate([self.t, sol.t[1:]])
        self.y = sol.y if first else np.hstack([self.y, sol.y[:, 1:]])

    def segment_of(self, ts) -> np.ndarray:
        starts = np.array([s[0] for s in self.segments])
        return np.clip(np.searchsorted(starts, np.atleast_1d(ts), side="right") - 1, 0, len(starts) - 1)

    def modes_at(self, t: float) -> np.ndarray:
        return self.segments[int(self.segment_of(t)[0])][2]

    def sol(self, ts):
        scalar = np.ndim(ts) == 0
        tt = np.atleast_1d(np.asarray(ts, dtype=float))
        idx = self.segment_of(tt)
        out = np.empty((self.y.shape[0], tt.size))
        for i in np.unique(idx):
            m = idx == i
            out[:, m] = self._dense[i](tt[m])
        return out[:, 0] if scalar else out


def _integrate(lay: _Layout, rhs, fd, ref, controller, events, t_final, method, rtol, atol,
               max_step, max_mode_changes) -> _Solution:
    """solve_ivp from 0 to ``t_final``; with Coulomb friction in segments between mode changes
    (:mod:`.friction`): terminal events when a slipping joint's rate reaches 0 or a stuck
    joint's holding torque reaches Fc, the modes re-decided at each."""
    from scipy.integrate import solve_ivp  # here: importing it costs 0.5 s, and identify --data never needs it
    fr = fd.friction
    iq, iv, iz = lay.iq, lay.iv, lay.iz
    ctrl_tau, jt = controller.torque, fd.joint_torque
    n_lim = len(events)
    out = _Solution()

    def joint_torque(t, x):
        q, v, z = x[iq], x[iv], x[iz]
        qd, vd, ad = ref(t)
        tau = jt(ctrl_tau(t, q, v, qd, vd, ad, z), v)
        return tau + fd.spring_torque(q) if fd._springs else tau

    x = lay.x0.copy()
    s = np.sign(x[iv])
    t0 = 0.0
    release = None
    if fr.hybrid:
        s = fr.decide_modes(x[iq], x[iv], joint_torque(0.0, x), s)
    while True:
        mode_events: list[_Event] = []
        if fr.hybrid:
            for k in fr.coulomb:
                def slips(t: float, y: np.ndarray, k: int = k, s: np.ndarray = s) -> float:
                    """> 0 while stuck joint k holds with less than its Coulomb limit."""
                    return fr.Fc[k] - abs(fr.held_torque(y[iq], y[iv], joint_torque(t, y), s)[k])

                def sticks(t: float, y: np.ndarray, k: int = k, sk: float = float(s[k])) -> float:
                    """> 0 while slipping joint k keeps the sign of its rate."""
                    return sk * y[lay.n + k]

                mode_events.append(_Event(slips if s[k] == 0 else sticks, True, -1, k))
        evs = list(events) + mode_events
        sol = solve_ivp(lambda t, y, s=s: rhs(t, y, s), (t0, t_final), x, method=method, rtol=rtol,
                        atol=atol, dense_output=True, events=evs or None, max_step=max_step)
        out.add(sol, s, n_lim)
        out.status, out.message = sol.status, sol.message
        if sol.status != 1:
            return out
        limit_hit = any(len(sol.t_events[i]) for i in range(n_lim)) and any(e.terminal for e in events)
        t_ev = float(sol.t[-1])
        if limit_hit or not mode_events or t_ev >= t_final:
            return out
        if len(out.segments) > max_mode_changes:
            k = next((e.joint for e, te in zip(mode_events, sol.t_events[n_lim:]) if len(te)), 0)
            raise WorkLimitError(f"stick-slip: more than {max_mode_changes} friction mode changes by "
                                 f"t = {t_ev:.6g} s (last at joint {k + 1} "
                                 f"'{fd.robot.joint_names[k]}'); lower Fc or raise the budget")
        x = sol.y[:, -1].copy()
        release = None
        for e, te in zip(mode_events, sol.t_events[n_lim:]):
            if len(te):
                if s[e.joint] == 0:
                    release = e.joint
                else:
                    x[lay.n + e.joint] = 0.0
        s_new = fr.decide_modes(x[iq], x[iv], joint_torque(t_ev, x), s, release=release)
        if np.array_equal(s_new, s):
            # the event sat on a jump of the applied torque in time (e.g. a feed-forward
            # sign(q̇_d)): decide just after it, and step over it with the modes kept
            dt_jump = 1e-9 * max(1.0, abs(t_ev))
            s_new = fr.decide_modes(x[iq], x[iv], joint_torque(t_ev + dt_jump, x), s, release=release)
            if np.array_equal(s_new, s) and t_ev + dt_jump < t_final:
                hop = solve_ivp(lambda t, y, s=s: rhs(t, y, s), (t_ev, t_ev + dt_jump), x,
                                method=method, rtol=rtol, atol=atol, dense_output=True,
                                events=list(events) or None)
                out.add(hop, s, n_lim)
                x, t_ev = hop.y[:, -1].copy(), float(hop.t[-1])
        s = s_new
        out.status = 0
        t0 = t_ev


def _limit_events(robot, q0, watch_limits: bool, stop_at_limits: bool):
    """Solver events for every joint limit (two per joint, ``ev.joint``/``ev.side`` set), and
    the joints already outside at t = 0 (an error with ``stop_at_limits``)."""
    n = robot.n
    lo, hi = robot.lower, robot.upper
    events: list[_Event] = []
    if not watch_limits:
        return events, []
    terminal, direction = bool(stop_at_limits), (-1 if stop_at_limits else 0)
    for k in range(n):
        def above_lower(t: float, x: np.ndarray, k: int = k) -> float:
            return x[k] - lo[k] + LIMIT_TOL

        def below_upper(t: float, x: np.ndarray, k: int = k) -> float:
            return hi[k] - x[k] + LIMIT_TOL

        events.append(_Event(above_lower, terminal, direction, k, "lower"))
        events.append(_Event(below_upper, terminal, direction, k, "upper"))
    initial_out = [(k, "lower" if q0[k] < lo[k] - LIMIT_TOL else "upper") for k in range(n)
                   if q0[k] < lo[k] - LIMIT_TOL or q0[k] > hi[k] + LIMIT_TOL]
    if stop_at_limits and initial_out:
        k, side = initial_out[0]
        raise UserError(f"joint {k + 1} '{robot.joint_names[k]}' starts outside its {side} limit "
                        f"({q0[k]:.6g} vs {(lo if side == 'lower' else hi)[k]:.6g}) at t = 0; "
                        "choose another start or run without --stop-at-limits")
    return events, initial_out


def _stop_message(robot, sol, events) -> str:
    """Which joint reached which limit when, for a run ended by a terminal event."""
    hits = [(float(te[0]), ev) for te, ev in zip(sol.t_events, events) if len(te)]
    t_hit, ev = min(hits, key=lambda h: h[0])
    k = ev.joint
    lim = (robot.lower if ev.side == "lower" else robot.upper)[k]
    unit = "rad" if robot.joint_types[k] == "revolute" else "m"
    return (f"joint {k + 1} '{robot.joint_names[k]}' reached its {ev.side} limit "
            f"{lim:.6g} {unit} at t = {t_hit:.6g} s; run stopped (--stop-at-limits)")


def _make_sampler(lay: _Layout, sol, ref, controller, fd, t_end: float):
    """``ts ↦ dict(t, q, v, a, q_des, e, e_dot, tau)`` from the dense output (the exact
    initial and final states at the ends); ``tau`` is the actuators' joint torque."""
    iq, iv, iz = lay.iq, lay.iv, lay.iz
    x0, y_end = lay.x0, sol.y[:, -1].copy()
    ctrl_tau, accel, jt = controller.torque, fd.accel, fd.joint_torque

    def sampler(ts: np.ndarray) -> dict:
        X = sol.sol(ts).T
        if ts[0] == 0.0:
            X[0] = x0
        if abs(ts[-1] - t_end) < 1e-12:
            X[-1] = y_end
        Q, V, Z = X[:, iq], X[:, iv], X[:, iz]
        A, TAU, QD, VD = (np.empty_like(Q) for _ in range(4))
        for r, t in enumerate(ts):
            qd, vd, ad = ref(t)
            TAU[r] = jt(ctrl_tau(t, Q[r], V[r], qd, vd, ad, Z[r]), V[r])
            A[r] = accel(Q[r], V[r], TAU[r], sol.modes_at(t))
            QD[r], VD[r] = qd, vd
        return dict(t=ts, q=Q, v=V, a=A, q_des=QD, e=QD - Q, e_dot=VD - V, tau=TAU)
    return sampler


#: a motor whose rate at the end is below this (rad/s, m/s) under a voltage has stalled
STALL_RATE = 1e-3


def _motor_summary(sol, lay: _Layout, reference, controller, fd, t_end: float) -> dict | None:
    """Voltage drive only: per joint the final rate q̇(T), the peak winding current
    ``(V − ke·G·q̇)/R`` (A; largest magnitude on a 2001-point grid with both ends, signed) and
    whether the motor stalled (|q̇(T)| < :data:`STALL_RATE` with a non-zero voltage at the end)."""
    if fd.drive != "voltage":
        return None
    act = fd.act
    ts = np.linspace(0.0, t_end, 2001)
    X = sol.sol(ts).T
    X[0], X[-1] = lay.x0, sol.y[:, -1]
    cur = np.empty((ts.size, lay.n))
    u = np.zeros(lay.n)
    for r, t in enumerate(ts):
        qd, vd, ad = reference(t)
        u = controller.torque(t, X[r, lay.iq], X[r, lay.iv], qd, vd, ad, X[r, lay.iz])
        cur[r] = (u - act.ke * act.gear * X[r, lay.iv]) / act.R
    peak = cur[np.abs(cur).argmax(axis=0), np.arange(lay.n)]
    rate = X[-1, lay.iv]
    return {"final_rate": rate.tolist(), "peak_current": peak.tolist(),
            "stalled": [bool(abs(w) < STALL_RATE and abs(v) > 0) for w, v in zip(rate, u)]}


def _settling_times(dense, lay: _Layout, reference, t_end: float, settle_band: float) -> list:
    """Per joint: the last time q leaves the band ``settle_band·|step|`` about its target (the
    reference at the end; 1 ms grid from the dense output); None (not settled) when the joint
    ends outside the band or that time is after 90 % of the run."""
    n = lay.n
    nf = int(min(20001, max(2001, t_end / 1e-3)))
    tf = np.linspace(0.0, t_end, nf)
    qf = dense(tf)[lay.iq]
    target = np.asarray(reference(t_end)[0], dtype=float)
    band = settle_band * np.abs(reference.step_size())
    band = np.where(band > 0, band, 1e-3)
    settling: list = []
    for k in range(n):
        if abs(qf[k, -1] - target[k]) > band[k]:   # never reaches its band: not settled
            settling.append(None)
            continue
        out_k = np.abs(qf[k] - target[k]) > band[k]
        if not out_k.any():
            settling.append(0.0)
            continue
        last = int(np.nonzero(out_k)[0][-1])
        ts_k = float(tf[min(last + 1, nf - 1)])
        settling.append(ts_k if ts_k <= 0.9 * t_end else None)
    return settling


def _limit_violations(robot, sol, events, initial_out, stopped, t_end: float) -> list[dict]:
    """Every excursion past a joint limit: joint, side, entry time, worst value, exit time."""
    lo, hi = robot.lower, robot.upper
    violations: list[dict] = []
    for k in range(robot.n):
        for side in ("lower", "upper"):
            ev_i = 2 * k + (0 if side == "lower" else 1)
            crossings = sorted(float(x) for x in sol.t_events[ev_i]) if events else []
            outside = (k, side) in initial_out
            start = 0.0   # where the current excursion began (read only while outside)
            spans: list[tuple[float, float]] = []
            for tc in crossings:
                if stopped and not outside:
                    spans.append((tc, tc))
                    break
                if outside:
                    spans.append((start, tc))
                    outside = False
                else:
                    start, outside = tc, True
            if outside:
                spans.append((start, t_end))
            lim = float((lo if side == "lower" else hi)[k])
            for a_, b_ in spans:
                worst = _extreme(sol.sol, k, a_, b_, lower=(side == "lower"))
                violations.append({"joint": k + 1, "name": robot.joint_names[k], "side": side,
                                   "time": a_, "exit_time": None if b_ >= t_end and b_ > a_ else b_,
                                   "value": worst, "limit": lim})
    violations.sort(key=lambda d: (d["time"], d["joint"]))
    return violations


def _extreme(dense, k: int, a: float, b: float, lower: bool) -> float:
    """Worst value of state ``k`` on [a, b] from the dense output: the minimum (``lower``) or
    maximum, located on a 257-point grid and refined by a bounded scalar search."""
    if b <= a:
        return float(dense(a)[k])
    from scipy.optimize import minimize_scalar
    sign = 1.0 if lower else -1.0
    tt = np.linspace(a, b, 257)
    vals = sign * dense(tt)[k]
    i = int(np.argmin(vals))
    lo, hi = tt[max(i - 1, 0)], tt[min(i + 1, tt.size - 1)]
    best = float(vals[i])
    if hi > lo:
        r = minimize_scalar(lambda t: sign * float(dense(t)[k]), bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-10 * max(1.0, b)})
        best = min(best, float(r.fun))
    return sign * best


def _grid(t_end: float, dt: float) -> np.ndarray:
    """0, dt, 2dt, … and ``t_end`` itself."""
    ts = np.arange(0.0, t_end + 0.5 * dt, dt)
    ts = ts[ts <= t_end + 1e-12]
    if ts.size == 0 or ts[-1] < t_end - 1e-9:
        ts = np.append(ts, t_end)
    return ts
