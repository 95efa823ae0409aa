"""A payload estimated from a log with the robot's model held fixed (``--payload-estimate``).

The torques the model explains (rigid body with its π, friction and armature of
``--actuators``, or any other prediction ``base``) are taken from the measured ones; what is
left is linear in the payload's 10 inertial parameters φ on link ``l`` (report order, about
the link origin, :mod:`linearity.model.params`): ``τ − τ_model = Y_l(q, q̇, q̈) φ``, Y_l the
regressor's columns of that link.

1. Mass and first moments (m, m·c) by least squares, the inertia taken as that of a point
   mass at c (iterated three times, it depends on m and c); their columns must be excited:
   a column-scaled condition number above :data:`COND_LIMIT` is an error naming it.
2. When the 10 columns are excited too (condition number ≤ :data:`COND_LIMIT`), all ten, and
   the inertia about the centre of mass ``I_c = I_O − m S(c)ᵀS(c)``.

Standard deviations: ``σ̂² (YᵀY)⁻¹`` for the linear parameters (independent noise, so
optimistic for filtered data), and for c and I_c from 2000 draws of that Gaussian.
"""
from __future__ import annotations

import numpy as np

from .._util.errors import UserError
from .._util.inputs import per_joint
from .regressor import condition_number, stacked_regressor

#: Column-scaled condition number above which a payload parameter group counts as not excited.
COND_LIMIT = 1.0e3


def model_torques(robot, data) -> np.ndarray:
    """(M, N) torques of ``robot``'s model on ``data`` (rates complete): rigid body (π, springs
    left out) plus the friction and armature of ``robot.actuators`` (Coulomb column filtered
    like τ when the rates were)."""
    from ..model.actuators import for_robot
    act = for_robot(robot)
    W = stacked_regressor(robot, data.q, data.v, data.a)
    m, n = data.n_samples, robot.n
    tau = (W @ robot.pi).reshape(m, n)
    sv = np.sign(data.v) if data.sign_v is None else data.sign_v
    return tau + act.Fv * data.v + act.Fc * sv + act.offset + act.armature * data.a


def _lsq(Y: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x, *_ = np.linalg.lstsq(Y, r, rcond=None)
    res = r - Y @ x
    dof = max(Y.shape[0] - Y.shape[1], 1)
    cov = float(res @ res) / dof * np.linalg.inv(Y.T @ Y)
    return x, cov


def _point_inertia(h: np.ndarray, m: float) -> np.ndarray:
    """(XX, XY, XZ, YY, YZ, ZZ) about the origin of a point mass m with first moment h = m·c."""
    if m <= 0:
        return np.zeros(6)
    J = (h @ h * np.eye(3) - np.outer(h, h)) / m
    return np.array([J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2]])


def _com_inertia(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(c, I_c as xx, xy, xz, yy, yz, zz) from report-order φ."""
    m, h = phi[9], phi[6:9]
    c = h / m
    Io = np.array([[phi[0], phi[1], phi[2]], [phi[1], phi[3], phi[4]], [phi[2], phi[4], phi[5]]])
    Ic = Io - m * (c @ c * np.eye(3) - np.outer(c, c))
    return c, np.array([Ic[0, 0], Ic[0, 1], Ic[0, 2], Ic[1, 1], Ic[1, 2], Ic[2, 2]])


def _point_mass_fit(Y: np.ndarray, r: np.ndarray, phi: np.ndarray, rounds: int) -> tuple[np.ndarray, np.ndarray]:
    """φ and its covariance with the payload taken as a point mass: ``rounds`` times, the
    inertia of a point mass at the current centre of mass, then mass and first moments by least
    squares on what it leaves of ``r`` (covariance zero outside them).  ``phi`` is updated."""
    for _ in range(rounds):
        phi[:6] = _point_inertia(phi[6:9], phi[9])
        x4, cov4 = _lsq(Y[:, 6:10], r - Y[:, :6] @ phi[:6])
        phi[6:10] = x4
    cov = np.zeros((10, 10))
    cov[6:, 6:] = cov4
    return phi, cov


def estimate_payload(robot, data, link, base: np.ndarray | None = None, seed: int = 0,
                     weights=None, rest_rate: float | None = None) -> dict:
    """The payload on ``link`` (name or 1-based number, :func:`linearity.model.payload.resolve_payload_link`)
    from ``data`` (rates complete); ``base``: the (M, N) torques already explained (default
    :func:`model_torques`).  Returns ``{link, mass, com, inertia, std: {mass, com, inertia},
    samples, condition_number, condition_number_inertia}`` (kg, m in the link frame, kg·m²
    about the CoM; inertia None when not excited).  ``weights``: per-joint row weights (e.g.
    1/σ_k of the model's residuals); ``rest_rate``: leave out the samples where a joint moves
    slower than this (rad/s), where stiction makes the friction unknown (they are counted in
    ``samples_at_rest``)."""
    from ..model.payload import resolve_payload_link
    j, _ = resolve_payload_link(robot, link, what="--payload-estimate link")
    base = model_torques(robot, data) if base is None else np.asarray(base, float)
    n = robot.n
    moving = np.ones(data.n_samples, bool) if rest_rate is None else (np.abs(data.v) >= rest_rate).all(axis=1)
    r = (np.asarray(data.tau, float) - base)[moving]
    w = np.ones(n) if weights is None else per_joint(weights, n, "joint weights", lower=0.0)
    r = (r * w).reshape(-1)
    Y = stacked_regressor(robot, data.q[moving], data.v[moving], data.a[moving])[:, 10 * (j - 1):10 * j]
    Y = Y * np.tile(w, int(moving.sum()))[:, None]
    c4 = condition_number(Y[:, 6:10], scaled=True)
    if not c4 <= COND_LIMIT:
        raise UserError(f"--payload-estimate {link}: the data do not excite the payload's mass and "
                        f"centre of mass (condition number {c4:.3g} > {COND_LIMIT:g}); use a log that "
                        "moves the joints before the payload through varied poses")
    c10 = condition_number(Y, scaled=True)
    full = bool(c10 <= COND_LIMIT)
    if full:
        phi, cov = _lsq(Y, r)
    else:
        phi, cov = _point_mass_fit(Y, r, np.zeros(10), rounds=3)
    m = float(phi[9])
    if not m > 0:
        raise UserError(f"--payload-estimate {link}: the estimated mass is {m:.3g} kg (not positive): "
                        "the log carries no payload there, or the model does not fit the log")
    c, Ic = _com_inertia(phi)   # (a non-rigid inertia is replaced by a point mass below)
    inertia_note = None
    if full:
        J = np.array([[Ic[0], Ic[1], Ic[2]], [Ic[1], Ic[3], Ic[4]], [Ic[2], Ic[4], Ic[5]]])
        lam = np.linalg.eigvalsh(J)
        if lam[0] < 0 or lam[2] > lam[0] + lam[1] + 1e-12:   # no rigid body has it: a point mass
            inertia_note = ("the estimated inertia is not that of a rigid body (principal moments "
                            + ", ".join(f"{x:.3g}" for x in lam) + " kg·m²): taken as a point mass")
            full = False
            phi, cov = _point_mass_fit(Y, r, phi, rounds=1)
            m = float(phi[9])
            if not m > 0:
                raise UserError(f"--payload-estimate {link}: the estimated mass is {m:.3g} kg (not "
                                "positive): the log carries no payload there, or the model does not fit")
            c, Ic = _com_inertia(phi)
    rng = np.random.default_rng(seed)
    idx = slice(0, 10) if full else slice(6, 10)
    draws = rng.multivariate_normal(phi[idx], cov[idx, idx], size=2000)
    sims = []
    for d in draws:
        p = phi.copy()
        p[idx] = d
        if p[9] > 0:
            sims.append(np.concatenate(_com_inertia(p)))
    S = np.std(np.array(sims), axis=0) if sims else np.full(9, np.inf)
    return {"link": robot.link_names[j - 1], "mass": m, "com": c.tolist(),
            "inertia": Ic.tolist() if full else None,
            "std": {"mass": float(np.sqrt(cov[9, 9])), "com": S[:3].tolist(),
                    "inertia": S[3:].tolist() if full else None},
            "samples": int(moving.sum()), "samples_at_rest": int((~moving).sum()),
            "condition_number": float(c4),
            "condition_number_inertia": float(c10), "inertia_note": inertia_note}


def estimate_drive_gains(robot, unloaded, loaded, mass: float, link, terms=(), shape=None) -> dict:
    """Drive gains K (joint torque per unit of the logged current, per joint) from an unloaded
    and a loaded log of the robot and the payload's known ``mass`` (kg) on ``link`` (Gautier &
    Briot's method): both logs (rates complete, ``tau`` holding the currents times the gear
    ratio) satisfy ``K_k i_k = Y_B β + F ξ`` (robot base parameters and the friction
    ``terms``), the loaded one plus the payload's ``Y_l φ``; with φ's mass known, and its first
    moments and inertia unknown, that is linear in (K, β, ξ, m·c, I) with the known mass
    column on the right.  Least squares with K > 0 (scipy ``lsq_linear``); standard deviations
    ``σ̂² (AᵀA)⁻¹``.  Returns ``{kt, std, samples, condition_number, payload_com}``."""
    from scipy.optimize import lsq_linear

    from ..dynamics.baseparams import base_parameters
    from ..model.payload import check_mass, resolve_payload_link
    from .regressor import build_regression, check_terms, extended_base
    m_kg = check_mass(mass, "--kt-estimate payload mass")
    if not m_kg > 0:
        raise UserError("--kt-estimate needs a payload mass > 0 kg (--payload MASS@LINK)")
    j, _ = resolve_payload_link(robot, link, what="--kt-estimate payload link")
    terms = check_terms(terms)
    bp = base_parameters(robot)
    bp = extended_base(robot, bp, terms) if terms else bp
    n = robot.n
    blocks, rhs = [], []
    for data, carried in ((unloaded, False), (loaded, True)):
        cf = data.filter_column if data.filtering else None
        reg = build_regression(robot, data.q, data.v, data.a, np.zeros_like(data.tau), bp, terms=terms,
                               check=False, sign_v=data.sign_v, shape=shape, column_filter=cf)
        M = data.n_samples
        cur = np.zeros((M * n, n))
        cur[np.arange(M * n), np.tile(np.arange(n), M)] = np.asarray(data.tau, float).reshape(-1)
        Yl = reg.W_full[:, 10 * (j - 1):10 * j] if carried else np.zeros((M * n, 10))
        blocks.append(np.hstack([cur, -reg.W, -Yl[:, :9]]))
        rhs.append(m_kg * Yl[:, 9])
    A, b = np.vstack(blocks), np.concatenate(rhs)
    cond = condition_number(A, scaled=True)
    if not np.isfinite(cond) or cond > 1e8:
        raise UserError(f"--kt-estimate: the two logs do not determine the drive gains (condition "
                        f"number {cond:.3g}); use logs with the payload moved through varied poses")
    lo = np.full(A.shape[1], -np.inf)
    lo[:n] = 1e-9
    sol = lsq_linear(A, b, bounds=(lo, np.full(A.shape[1], np.inf)), method="bvls")
    x = sol.x
    res = b - A @ x
    dof = max(A.shape[0] - A.shape[1], 1)
    cov = float(res @ res) / dof * np.linalg.pinv(A.T @ A)
    std = np.sqrt(np.abs(np.diag(cov)))
    h = x[n + bp.rank + 6:n + bp.rank + 9]
    return {"kt": x[:n].tolist(), "std": std[:n].tolist(), "samples": int(unloaded.n_samples + loaded.n_samples),
            "condition_number": float(cond), "payload_com": (h / m_kg).tolist(), "link": robot.link_names[j - 1]}
