"""Exciting trajectories for identification, and the report's non-exciting motion.

Lesson of the report (ch. 4.2): with no controller only a constant voltage could be put on
the motors, the joints turned at nearly constant speed, ``q̈ ≈ 0``, and the regression
``τ = K Ψ`` became ill-conditioned (some masses came out negative).  Identification needs a
trajectory that excites every base parameter; the usual measure is the condition number of the
stacked base regressor ``W_B`` (:mod:`linearity.identification.regressor`).

* :class:`FourierTrajectory` — a finite Fourier series per joint (Swevers, Ganseman, Tükel,
  De Schutter & Van Brussel 1997), periodic with fundamental ``ω_f = 2π/T_f``:

      q_j(t) = q0_j + Σ_l [ a_jl/(ω_f l) sin(ω_f l t) − b_jl/(ω_f l) cos(ω_f l t) ]
      q̇_j(t) = Σ_l [ a_jl cos(ω_f l t) + b_jl sin(ω_f l t) ]
      q̈_j(t) = Σ_l ω_f l [ −a_jl sin(ω_f l t) + b_jl cos(ω_f l t) ]      (l = 1 … L)

  q, q̇, q̈ are linear in the coefficients, so joint position/velocity/acceleration limits on a
  time grid are *linear* constraints.
* :func:`optimise_fourier` — chooses the coefficients to minimise ``log cond(W_B)`` over one
  period (SciPy SLSQP, exact gradient from RNEA derivatives, a few seeded starts), subject to those
  limits.
* :class:`ConstantVelocity` — the report's constant-voltage motion: every joint sweeps its range
  at a nearly constant rate (``ripple`` = relative speed variation), so ``q̈ ≈ 0``.

Both are :class:`linearity.simulation.Reference` objects, so the simulator can track them.
Units: rad, rad/s, rad/s² (m, m/s, m/s² for prismatic joints), seconds.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._util.errors import UserError
from .._util.parallel import single_threaded_blas
from .._util.pin import symmetric
from ..dynamics.baseparams import BaseParameters, base_parameters
from ..simulation.references import Reference
from .regressor import condition_number, stacked_regressor

#: Default velocity / acceleration limits (rad/s, rad/s²) when the model gives none:
#: moderate values for a small DC-motor arm like ODTÜ-ASELSAN.
DEFAULT_VMAX = 1.5
DEFAULT_AMAX = 6.0
#: Default distance kept from each joint limit (fraction of the range, at most 0.1 rad).
DEFAULT_MARGIN = 0.05


class FourierTrajectory(Reference):
    """Finite Fourier series per joint (module docstring). ``a``, ``b``: (N, L) in rad/s;
    ``q0``: (N,) offsets in rad; ``period``: T_f in s."""

    def __init__(self, q0, a, b, period: float):
        self.q0 = np.asarray(q0, dtype=float).reshape(-1)
        self.a = np.atleast_2d(np.asarray(a, dtype=float))
        self.b = np.atleast_2d(np.asarray(b, dtype=float))
        self.n = self.q0.size
        if self.a.shape != self.b.shape or self.a.shape[0] != self.n:
            raise UserError("Fourier coefficients a, b must both be (N, L) with N = len(q0)")
        if not period > 0:
            raise UserError(f"Fourier period must be > 0 s, got {period}")
        self.period = float(period)
        self.L = self.a.shape[1]
        self.wf = 2 * np.pi / self.period

    # -------------------------------------------------------------- vector form
    @classmethod
    def from_vector(cls, x: np.ndarray, n: int, L: int, period: float) -> FourierTrajectory:
        """From ``x = [q0 (N), a (N·L), b (N·L)]``."""
        x = np.asarray(x, dtype=float)
        return cls(x[:n], x[n:n + n * L].reshape(n, L), x[n + n * L:].reshape(n, L), period)

    def vector(self) -> np.ndarray:
        return np.concatenate([self.q0, self.a.reshape(-1), self.b.reshape(-1)])

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, q̇, q̈)`` at the times ``t`` (array of M): three (M, N) arrays."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        lw = self.wf * np.arange(1, self.L + 1)          # (L,)
        s, c = np.sin(np.outer(t, lw)), np.cos(np.outer(t, lw))  # (M, L)
        q = self.q0 + s @ (self.a / lw).T - c @ (self.b / lw).T
        v = c @ self.a.T + s @ self.b.T
        acc = -s @ (self.a * lw).T + c @ (self.b * lw).T
        return q, v, acc

    def __call__(self, t):
        q, v, a = self.sample([t])
        return q[0], v[0], a[0]

    def start(self):
        return self.sample([0.0])[0][0]

    def start_rate(self) -> np.ndarray:
        return self.sample([0.0])[1][0]

    def step_size(self):
        return np.zeros(self.n)

    def describe(self) -> dict:
        return {"reference": "fourier", "period": self.period, "harmonics": self.L,
                "q0": self.q0.tolist(), "a": self.a.tolist(), "b": self.b.tolist()}


def fourier_basis(t: np.ndarray, n: int, L: int, period: float) -> tuple[np.ndarray, ...]:
    """Matrices ``Bq, Bv, Ba`` ((M·N) × (N + 2NL), rows time-major: joint 1…N of t_1, …) with
    ``q = Bq x`` etc. for ``x = FourierTrajectory.vector()``."""
    t = np.asarray(t, dtype=float)
    M = t.size
    wf = 2 * np.pi / period
    lw = wf * np.arange(1, L + 1)
    s, c = np.sin(np.outer(t, lw)), np.cos(np.outer(t, lw))
    nx = n + 2 * n * L
    Bq, Bv, Ba = (np.zeros((M, n, nx)) for _ in range(3))
    for j in range(n):
        ia = n + j * L + np.arange(L)
        ib = n + n * L + j * L + np.arange(L)
        Bq[:, j, j] = 1.0
        Bq[:, j, ia] = s / lw
        Bq[:, j, ib] = -c / lw
        Bv[:, j, ia] = c
        Bv[:, j, ib] = s
        Ba[:, j, ia] = -s * lw
        Ba[:, j, ib] = c * lw
    return tuple(B.reshape(M * n, nx) for B in (Bq, Bv, Ba))


class ConstantVelocity(Reference):
    """The report's constant-voltage motion: joint j moves from ``q_start_j`` at the rate
    ``v_j (1 + ripple·sin(2π t / T_r))`` (``T_r`` = ``ripple_period``), i.e.
    ``q_j(t) = q_start_j + v_j t + v_j ripple T_r/(2π) (1 − cos(2π t/T_r))``;
    ``q̈_j = v_j ripple (2π/T_r) cos(2π t/T_r)`` is small."""

    def __init__(self, q_start, rate, ripple: float = 0.02, ripple_period: float = 5.0):
        self.q_start = np.asarray(q_start, dtype=float).reshape(-1)
        self.rate = np.asarray(rate, dtype=float).reshape(-1)
        self.n = self.q_start.size
        if self.rate.size != self.n:
            raise UserError("constant-velocity motion: q_start and rate must have N entries each")
        if not ripple_period > 0:
            raise UserError(f"ripple period must be > 0 s, got {ripple_period}")
        self.ripple, self.Tr = float(ripple), float(ripple_period)

    def sample(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))[:, None]
        w = 2 * np.pi / self.Tr
        r = self.ripple
        q = self.q_start + self.rate * (t + r / w * (1 - np.cos(w * t)))
        v = self.rate * (1 + r * np.sin(w * t))
        a = self.rate * r * w * np.cos(w * t)
        return q, v, a

    def __call__(self, t):
        q, v, a = self.sample([t])
        return q[0], v[0], a[0]

    def start(self):
        return self.q_start

    def start_rate(self) -> np.ndarray:
        return self.sample([0.0])[1][0]

    def describe(self) -> dict:
        return {"reference": "constant-velocity", "q_start": self.q_start.tolist(),
                "rate": self.rate.tolist(), "ripple": self.ripple, "ripple_period": self.Tr}


# --------------------------------------------------------------------------- limits
@dataclass
class Limits:
    """Box limits per joint: positions ``lower, upper`` (after the margin), ``vmax``, ``amax``."""

    lower: np.ndarray
    upper: np.ndarray
    vmax: np.ndarray
    amax: np.ndarray

    def to_dict(self) -> dict:
        return {k: np.asarray(getattr(self, k)).tolist() for k in ("lower", "upper", "vmax", "amax")}


def joint_limits(robot, vmax=None, amax=None, margin: float = DEFAULT_MARGIN,
                 max_range: float = 2 * np.pi) -> Limits:
    """The robot's position limits shrunk by ``margin`` × range (≤ 0.1 rad each side; ranges
    wider than ``max_range`` — continuous joints — are cut to it around their middle), with
    velocity/acceleration limits ``vmax``/``amax`` (one number or N; defaults
    :data:`DEFAULT_VMAX`, :data:`DEFAULT_AMAX`)."""
    n = robot.n
    lo, hi = np.asarray(robot.lower, float).copy(), np.asarray(robot.upper, float).copy()
    mid = 0.5 * (lo + hi)
    wide = ~np.isfinite(hi - lo) | (hi - lo > max_range)
    mid = np.where(np.isfinite(mid), mid, 0.0)
    lo = np.where(wide, mid - max_range / 2, lo)
    hi = np.where(wide, mid + max_range / 2, hi)
    d = np.minimum(margin * (hi - lo), 0.1)
    vm = np.broadcast_to(np.asarray(DEFAULT_VMAX if vmax is None else vmax, float), (n,)).copy()
    am = np.broadcast_to(np.asarray(DEFAULT_AMAX if amax is None else amax, float), (n,)).copy()
    if (vm <= 0).any() or (am <= 0).any() or not (np.isfinite(vm).all() and np.isfinite(am).all()):
        raise UserError("velocity and acceleration limits must be positive numbers")
    return Limits(lo + d, hi - d, vm, am)


def constant_velocity(robot, duration: float, limits: Limits | None = None,
                      ripple: float = 0.02) -> ConstantVelocity:
    """The report's motion for ``duration`` s: every joint sweeps from its lower to its upper
    limit (``limits``, default :func:`joint_limits`) at constant rate, capped by ``vmax``;
    three ripple periods in the run."""
    lim = joint_limits(robot) if limits is None else limits
    if not duration > 0:
        raise UserError(f"duration must be > 0 s, got {duration}")
    span = lim.upper - lim.lower
    rate = np.minimum(span / duration / (1 + abs(ripple)), lim.vmax / (1 + abs(ripple)))
    return ConstantVelocity(lim.lower, rate, ripple=ripple, ripple_period=duration / 3)


# --------------------------------------------------------------------------- optimisation
@dataclass
class ExcitationResult:
    """Outcome of :func:`optimise_fourier`."""

    trajectory: FourierTrajectory
    cond: float
    cond_start: float
    limits: Limits
    n_eval: int
    iterations: int
    success: bool
    message: str
    history: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"cond": self.cond, "cond_start": self.cond_start, "limits": self.limits.to_dict(),
                "n_eval": self.n_eval, "iterations": self.iterations, "success": self.success,
                "message": self.message, "trajectory": self.trajectory.describe()}


def trajectory_condition(robot, traj, times, bp: BaseParameters, scaled: bool = False) -> float:
    """``cond(W_B)`` of ``traj`` (anything with ``sample(t)``) sampled at ``times``."""
    Q, V, A = traj.sample(times)
    return condition_number(stacked_regressor(robot, Q, V, A)[:, bp.base_index], scaled=scaled)


def optimise_fourier(robot, bp: BaseParameters | None = None, harmonics: int = 5,
                     period: float = 10.0, limits: Limits | None = None, n_eval: int = 50,
                     n_check: int = 200, starts: int = 3, maxiter: int = 80, seed: int = 0,
                     progress=None) -> ExcitationResult:
    """Fourier coefficients minimising ``log cond(W_B)`` over one period (module docstring).

    ``n_eval``: samples per period in the objective; ``n_check``: grid on which the limits are
    imposed (linear inequalities); ``starts``: random feasible starts (seeded), the best kept;
    ``progress``: optional callable ``(str) -> None``."""
    from scipy.optimize import minimize

    bp = base_parameters(robot) if bp is None else bp
    lim = joint_limits(robot) if limits is None else limits
    n, L = robot.n, int(harmonics)
    if L < 1:
        raise UserError(f"harmonics must be >= 1, got {harmonics}")
    if not period > 0:
        raise UserError(f"period must be > 0 s, got {period}")
    from ..dynamics.guard import check_excitation
    check_excitation(n, L, max(1, int(starts)), n_eval=n_eval, n_check=n_check, maxiter=maxiter)
    t_eval = np.arange(n_eval) * period / n_eval
    t_chk = np.arange(n_check) * period / n_check
    Bq, Bv, Ba = fourier_basis(t_chk, n, L, period)
    lo_r, hi_r = np.tile(lim.lower, n_check), np.tile(lim.upper, n_check)
    vm, am = np.tile(lim.vmax, n_check), np.tile(lim.amax, n_check)
    # A x >= -c  (SLSQP 'ineq': fun(x) >= 0), all linear
    G = np.vstack([Bq, -Bq, Bv, -Bv, Ba, -Ba])
    h = np.concatenate([-lo_r, hi_r, vm, vm, am, am])
    cons = [{"type": "ineq", "fun": lambda x: G @ x + h, "jac": lambda x: G}]
    objective = _LogCondition(robot, bp, t_eval, n, L, period)
    rng = np.random.default_rng(seed)
    with single_threaded_blas():   # thousands of small SVDs: threads only cost here
        best, cond_start, total_it = _search(objective, rng, n, L, period, lim, Bq, Bv, Ba, G, h,
                                             cons, starts, maxiter, progress, minimize)
    f, x, res = best
    traj = FourierTrajectory.from_vector(x, n, L, period)
    return ExcitationResult(trajectory=traj, cond=float(np.exp(f)), cond_start=cond_start,
                            limits=lim, n_eval=n_eval, iterations=total_it,
                            success=bool(res.success), message=str(res.message))


class _LogCondition:
    """``f(x) = log cond(W_B(x))`` of a Fourier trajectory sampled at ``t_eval``, and its exact
    gradient.  With ``W = U Σ Vᵀ``, ``dσ_i = u_iᵀ dW v_i``, and the block of ``W v_i`` of sample
    k is the inverse-dynamics torque ``τ(q_k, q̇_k, q̈_k)`` of the parameters ``v_i`` (zero off
    the base columns): Pinocchio's RNEA derivatives with those parameters give its derivative,
    and the basis matrices carry it to ``x``.  Parameters need not be physical, but a Pinocchio
    inertia needs a mass: each link gets a mass shift ``S`` that is subtracted again
    (``τ(p) = τ(p + S) − τ(S)``, RNEA being linear in the parameters; the difference also
    cancels what is not, such as the model's armature)."""

    def __init__(self, robot, bp: BaseParameters, t_eval: np.ndarray, n: int, L: int,
                 period: float):
        from .._util.pin import pin
        from ..model.params import permutation_pinocchio_from_report
        self.pin, self.n, self.L, self.period, self.t = pin, n, L, period, t_eval
        self.model = robot.model
        self.data = self.model.createData()
        # report column c is Pinocchio column inv[c]: pick the base columns straight from Pinocchio
        inv = np.argsort(permutation_pinocchio_from_report(self.model.nv))
        self.cols = inv[np.asarray(bp.base_index)]
        self.B = fourier_basis(t_eval, n, L, period)
        self.dmodel = pin.Model(self.model)          # a copy, for RNEA with given parameters
        self.ddata = self.dmodel.createData()
        self._x: np.ndarray | None = None

    def _svd(self, x: np.ndarray):
        """``(Q, V, A, U, s, Vt)`` at ``x``, kept for the gradient at the same point."""
        if self._x is None or not np.array_equal(x, self._x):
            tr = FourierTrajectory.from_vector(x, self.n, self.L, self.period)
            Q, V, A = tr.sample(self.t)
            reg = self.pin.computeJointTorqueRegressor
            W = np.vstack([np.asarray(reg(self.model, self.data, Q[k], V[k], A[k]))[:, self.cols]
                           for k in range(len(self.t))])
            self._x, self._last = x.copy(), (Q, V, A, *np.linalg.svd(W, full_matrices=False))
        return self._last

    def __call__(self, x: np.ndarray) -> float:
        s = self._svd(x)[4]
        return float(np.log(s[0]) - np.log(max(s[-1], 1e-300)))

    def _set_parameters(self, p: np.ndarray) -> None:
        """The derivative model's link parameters (Pinocchio order, 10 per joint)."""
        Inertia = self.pin.Inertia.FromDynamicParameters
        for j in range(1, self.dmodel.njoints):
            self.dmodel.inertias[j] = Inertia(p[10 * (j - 1):10 * j])

    def _torque_jacobians(self, p: np.ndarray, Q, V, A) -> np.ndarray:
        """``[∂τ/∂q, ∂τ/∂q̇, ∂τ/∂q̈]`` (M, 3, N, N) of parameters ``p`` at each sample."""
        self._set_parameters(p)
        out = np.empty((len(Q), 3, self.n, self.n))
        for k in range(len(Q)):
            self.pin.computeRNEADerivatives(self.dmodel, self.ddata, Q[k], V[k], A[k])
            out[k, 0], out[k, 1] = self.ddata.dtau_dq, self.ddata.dtau_dv
            out[k, 2] = symmetric(self.ddata.M)
        return out

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """``∂f/∂x`` (class docstring)."""
        Q, V, A, U, s, Vt = self._svd(x)
        nt, N = len(self.t), self.n
        full = np.zeros((2, 10 * (self.model.njoints - 1)))
        full[:, self.cols] = Vt[[0, -1]]
        shift = np.zeros(full.shape[1])
        shift[0::10] = 1.0 + np.abs(full[:, 0::10]).max(axis=0)
        J0 = self._torque_jacobians(shift, Q, V, A)
        w = (U[:, 0] / s[0]).reshape(nt, N), (-U[:, -1] / max(s[-1], 1e-300)).reshape(nt, N)
        R: np.ndarray = np.zeros(())                     # (M, 3, N): rows uᵀ ∂τ/∂(q, q̇, q̈)
        for i, wi in enumerate(w):
            R = R + np.einsum("ki,kdij->kdj", wi, self._torque_jacobians(full[i] + shift, Q, V, A) - J0)
        g: np.ndarray = np.zeros(())
        for d in range(3):
            g = g + R[:, d].reshape(-1) @ self.B[d]
        return g


def _search(objective, rng, n, L, period, lim, Bq, Bv, Ba, G, h, cons, starts, maxiter, progress,
            minimize):
    """The multistart SLSQP loop of :func:`optimise_fourier`: ``(best (f, x, res), the best
    starting condition number, total iterations)``."""
    best = None
    cond_start = np.inf
    total_it = 0
    for k in range(max(1, starts)):
        x0 = _feasible_start(rng, n, L, period, lim, Bq, Bv, Ba)
        f0 = objective(x0)
        cond_start = min(cond_start, float(np.exp(f0)))
        it = [0]

        def callback(xk, k=k, it=it):
            it[0] += 1
            if progress and it[0] % 10 == 0:
                progress(f"excitation start {k + 1}/{starts}, iteration {it[0]}: "
                         f"cond {np.exp(objective(xk)):.4g}")

        res = minimize(objective, x0, jac=objective.gradient, method="SLSQP", constraints=cons,
                       callback=callback, options={"maxiter": maxiter, "ftol": 1e-6})
        x = res.x if np.all(G @ res.x + h >= -1e-7) else x0
        f = objective(x)
        total_it += int(res.nit)
        if progress:
            progress(f"excitation start {k + 1}/{starts}: cond {np.exp(f0):.3g} -> {np.exp(f):.3g}")
        if best is None or f < best[0]:
            best = (f, x, res)
    assert best is not None   # the loop ran at least once
    return best, cond_start, total_it


def _feasible_start(rng, n, L, period, lim: Limits, Bq, Bv, Ba) -> np.ndarray:
    """Random coefficients (amplitudes falling as 1/l) scaled down until every limit holds
    on the check grid; offsets at the middle of each range."""
    mid = 0.5 * (lim.lower + lim.upper)
    a = rng.normal(size=(n, L)) / np.arange(1, L + 1)
    b = rng.normal(size=(n, L)) / np.arange(1, L + 1)
    x = np.concatenate([mid, a.reshape(-1), b.reshape(-1)])
    xc = x.copy()
    xc[:n] = 0.0
    M = Bq.shape[0] // n
    dq = (Bq @ xc).reshape(M, n)
    dv = (Bv @ xc).reshape(M, n)
    da = (Ba @ xc).reshape(M, n)
    half = 0.5 * (lim.upper - lim.lower)
    s = np.min(np.stack([half / np.maximum(np.abs(dq).max(0), 1e-12),
                         lim.vmax / np.maximum(np.abs(dv).max(0), 1e-12),
                         lim.amax / np.maximum(np.abs(da).max(0), 1e-12)]), axis=0)
    s = 0.9 * s  # per joint
    a *= s[:, None]
    b *= s[:, None]
    return np.concatenate([mid, a.reshape(-1), b.reshape(-1)])
