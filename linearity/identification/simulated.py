"""Simulated identification data: a robot tracks a reference under computed torque, with
seeded noise (:func:`synthetic`); the one module of identification that simulates."""
from __future__ import annotations

import numpy as np

from .._util.errors import UserError
from .._util.inputs import per_joint
from .data import Measurements, estimate_derivatives


def synthetic(robot, reference, duration: float, dt: float = 0.01, noise_tau=0.0, noise_q=0.0,
              seed: int = 0, positions_only: bool = False, kp: float = 100.0, kv: float = 20.0,
              cutoff: float | None = None, rtol: float = 1e-8, atol: float = 1e-10) -> Measurements:
    """Simulated measurements: ``robot`` tracks ``reference`` under computed torque (exact
    model, acceleration gains ``kp`` 1/s², ``kv`` 1/s; :mod:`linearity.simulate`), starting on
    the reference (position and rate), sampled every ``dt`` s for ``duration`` s.

    The sampled (q, q̇, q̈, τ) satisfy the equations of motion to the integrator's accuracy
    (q̈ is the forward dynamics of the applied τ).  Then seeded Gaussian noise is added:
    ``noise_tau`` (N·m, one number or per joint) on τ, ``noise_q`` (rad) on q.  With
    ``positions_only`` the exact rates are discarded and q̇, q̈ estimated from the noisy q by
    :func:`estimate_derivatives` (the report's situation); otherwise the exact q̇, q̈ are kept."""
    from ..simulation import ComputedTorque, simulate
    n = robot.n
    if not (duration > 0 and dt > 0):
        raise UserError(f"duration and dt must be > 0 s, got {duration}, {dt}")
    q0 = reference.start()
    v0 = reference.start_rate() if hasattr(reference, "start_rate") else np.zeros(n)
    ctrl = ComputedTorque(robot, kp=kp, kv=kv)
    res = simulate(robot, ctrl, reference, t_final=float(duration), dt=float(dt), q0=q0, v0=v0,
                   rtol=rtol, atol=atol, watch_limits=False)
    rng = np.random.default_rng(seed)
    s_tau = per_joint(noise_tau, n, "the torque noise level", lower=0.0)
    s_q = per_joint(noise_q, n, "the position noise level", lower=0.0)
    tau = res.tau + rng.normal(size=res.tau.shape) * s_tau
    q = res.q + rng.normal(size=res.q.shape) * s_q
    meta = {"simulated": True, "controller": ctrl.describe(), "reference": reference.describe(),
            "noise_tau": s_tau.tolist(), "noise_q": s_q.tolist(), "seed": seed, "dt": dt,
            "duration": duration, "max_tracking_error": float(np.abs(res.e).max())}
    m = Measurements(res.t.copy(), q, tau, res.v.copy(), res.a.copy(), source="simulated", meta=meta)
    if positions_only:
        m = estimate_derivatives(Measurements(m.t, m.q, m.tau, source=m.source, meta=meta), cutoff=cutoff)
    return m
