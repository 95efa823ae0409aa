"""Least-squares estimates of the base inertial parameters, their uncertainty, and a
physically consistent variant (report ch. 4.1, eq. 4.14).

Plain estimate (:func:`least_squares`) on the base regressor ``W_B`` (full column rank when
the trajectory excites the robot):

* ordinary LS: ``β̂ = argmin ‖y − W_B β‖²``, ``σ̂² = ‖y − W_B β̂‖²/(m − r)``,
  ``cov(β̂) = σ̂² (W_Bᵀ W_B)⁻¹``;
* weighted LS (Gautier 1997): rows of joint k divided by ``σ_k``, either given or estimated from
  the OLS residuals of joint k (``σ̂_k² = ‖r_k‖² m / (M (m − r))``); then the same formulas on the
  weighted rows (``cov = s² (W̃ᵀW̃)⁻¹``, ``s² ≈ 1``);
* standard deviations ``σ_β = sqrt(diag cov)``, relative ones ``σ_β/|β̂|``;
* the condition number of the (weighted) ``W_B``; above :data:`COND_LIMIT` the estimate is
  flagged ill-conditioned (the report's failure: constant-voltage motion, ``q̈ ≈ 0``).

These formulas assume independent noise on τ only; with q̇, q̈ estimated by filtering, the
noise is correlated in time and in the regressor, and the standard deviations are optimistic.

Physically consistent estimate (:func:`consistent_least_squares`): least squares on the full
``π`` subject to every link's pseudo-inertia ``J(π_j) ⪰ 0`` (Wensing, Kim & Slotine 2017; so no
negative mass, no impossible inertia), written ``J(π_j) = L_j L_jᵀ`` with ``L_j`` lower-triangular,
diagonal ≥ 0 (the constraint machinery of :mod:`linearity.model.validity`), solved by
CasADi/IPOPT.  Only ``β = Kπ`` is seen by the data; the rest of ``π`` is fixed by a tiny
regulariser ``λ ‖N_Kᵀ (π − π_prior)‖²`` acting only in the null space of K (no bias on β while no
constraint is active), with ``π_prior`` the model's own (CAD) parameters or zero.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._util import ipopt
from .._util.errors import UserError
from .._util.inputs import per_joint
from ..model import params as P
from .regressor import Regression, condition_number

#: Condition number of the (weighted) base regressor above which the estimate is flagged.
COND_LIMIT = 1.0e3


@dataclass
class Estimate:
    """A base-parameter estimate. Arrays are in ``bp.names`` order (SI units)."""

    names: list[str]
    beta: np.ndarray
    std: np.ndarray
    cov: np.ndarray
    cond: float
    cond_scaled: float
    sigma_joint: np.ndarray
    rms_joint: np.ndarray
    method: str
    n_rows: int
    dof: int
    flags: list[str] = field(default_factory=list)

    @property
    def rel_std(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.beta != 0, self.std / np.abs(self.beta), np.inf)

    @property
    def ill_conditioned(self) -> bool:
        return not (self.cond <= COND_LIMIT)

    def to_dict(self) -> dict:
        return {"method": self.method, "names": list(self.names), "beta": self.beta.tolist(),
                "std": self.std.tolist(), "rel_std": self.rel_std.tolist(), "cond": self.cond,
                "cond_scaled": self.cond_scaled, "ill_conditioned": self.ill_conditioned,
                "sigma_joint": self.sigma_joint.tolist(), "rms_joint": self.rms_joint.tolist(),
                "n_rows": self.n_rows, "dof": self.dof, "flags": list(self.flags)}


def _reduce(W: np.ndarray, y: np.ndarray | None = None):
    """A tall ``W`` (and ``y``) reduced by a QR factorisation to ``R`` (and ``Qᵀy``): the same
    least-squares problem (``‖Wx − y‖² = ‖Rx − Qᵀy‖² + const``) and singular values, at a
    fraction of the cost of an SVD of ``W``."""
    if W.shape[0] <= 2 * W.shape[1]:
        return W, y
    if y is None:
        return np.asarray(np.linalg.qr(W, mode="r")), None
    p = W.shape[1]   # the R of [W | y] holds R and Qᵀy (no explicit Q: half the work)
    Ra = np.asarray(np.linalg.qr(np.column_stack([W, y]), mode="r"))
    return Ra[:p, :p], Ra[:p, p]


def _solve(W: np.ndarray, y: np.ndarray):
    """LS by SVD (of the QR factor): (β, (WᵀW)⁻¹, singular values, the reduced W); pseudo-inverse
    when rank deficient."""
    tol_shape = max(W.shape)
    W, y = _reduce(W, y)
    U, s, Vt = np.linalg.svd(W, full_matrices=False)
    tol = s[0] * tol_shape * np.finfo(float).eps if s.size else 0.0
    sinv = np.where(s > tol, 1.0 / np.where(s > tol, s, 1.0), 0.0)
    beta = Vt.T @ (sinv * (U.T @ y))
    inv = (Vt.T * sinv ** 2) @ Vt
    if np.any(s <= tol):
        inv = np.full_like(inv, np.inf)
    return beta, inv, s, W


def least_squares(reg: Regression, weighted: bool = False, sigma=None) -> Estimate:
    """Ordinary (``weighted=False``) or weighted least squares on the base parameters (module
    docstring).  ``sigma``: known per-joint torque-noise std devs for WLS (default: estimated
    from the OLS residuals)."""
    m, r = reg.W.shape
    n = reg.n_joints
    M = reg.n_samples
    if m <= r:
        raise UserError(f"{M} samples give {m} equations for {r} base parameters; use more data")
    beta, inv, s, Rf = _solve(reg.W, reg.y)
    res = reg.y - reg.W @ beta
    s2 = float(res @ res) / (m - r)
    rk = res.reshape(M, n)
    sig_j = np.sqrt(np.sum(rk ** 2, axis=0) / M * m / (m - r))
    method = "ols"
    Ww, yw = reg.W, reg.y
    if weighted:
        if sigma is not None:
            sig_j = per_joint(sigma, n, "noise levels for weighting", lower=0.0, strict=True)
        w = 1.0 / np.maximum(sig_j, 1e-12 * max(float(np.abs(reg.y).max()), 1e-300))
        reg_w = reg.with_weights(w)
        Ww, yw = reg_w.weighted()
        beta, inv, s, Rf = _solve(Ww, yw)
        resw = yw - Ww @ beta
        s2 = float(resw @ resw) / (m - r)
        res = reg.y - reg.W @ beta
        rk = res.reshape(M, n)
        method = "wls"
    cov = s2 * inv
    std = np.sqrt(np.abs(np.diag(cov)))
    tol = s[0] * max(Ww.shape) * np.finfo(float).eps
    cond = float(s[0] / s[-1]) if s[-1] > tol else float("inf")
    est = Estimate(names=list(reg.bp.names), beta=beta, std=std, cov=cov, cond=cond,
                   cond_scaled=condition_number(Rf, scaled=True), sigma_joint=sig_j,  # W = QR: same columns' norms
                   rms_joint=np.sqrt(np.mean(rk ** 2, axis=0)), method=method, n_rows=m, dof=m - r)
    est.flags = flags(est)
    return est


def flags(est: Estimate) -> list[str]:
    """Warnings in words: ill-conditioning (naming the condition number), rank deficiency,
    parameters whose standard deviation exceeds their value."""
    out = []
    if not np.isfinite(est.cond):
        out.append("the base regressor is rank deficient (condition number infinite): the data "
                   "do not determine every base parameter; use an exciting trajectory")
    elif est.ill_conditioned:
        out.append(f"ill-conditioned: condition number of the base regressor {est.cond:.3g} > "
                   f"{COND_LIMIT:g}; the estimates are unreliable; use an exciting trajectory "
                   "(e.g. --excitation fourier)")
    loose = [nm for nm, rs in zip(est.names, est.rel_std) if not rs < 1.0]
    if loose:
        out.append("standard deviation larger than the value for " + ", ".join(loose)
                   + " (not determined by these data, or truly near zero)")
    return out


def predict(reg: Regression, beta: np.ndarray) -> np.ndarray:
    """Predicted torques (M, N) ``W_B β``."""
    return (reg.W @ beta).reshape(reg.n_samples, reg.n_joints)


def prediction_rms(reg: Regression, beta: np.ndarray) -> np.ndarray:
    """Per-joint RMS (N·m) of measured minus predicted torques on ``reg`` (e.g. held-out data)."""
    e = reg.y.reshape(reg.n_samples, reg.n_joints) - predict(reg, beta)
    return np.sqrt(np.mean(e ** 2, axis=0))


# --------------------------------------------------------------------------- link checks
def implied_parameters(bp, beta: np.ndarray, prior: np.ndarray) -> np.ndarray:
    """The full ``π`` closest to ``prior`` (Euclidean, SI) with ``K π = β``:
    ``π = prior + K⁺ (β − K prior)``.  It shows what the estimate implies for each link when
    the non-identifiable parts are taken from the prior."""
    prior = np.asarray(prior, dtype=float)
    return prior + np.linalg.pinv(bp.K) @ (np.asarray(beta, float) - bp.K @ prior)


def link_report(pi: np.ndarray, link_names: list[str]) -> list[dict]:
    """Per link: mass, smallest eigenvalue of the pseudo-inertia (≥ 0 ⇔ consistent), and the
    broken conditions in words (:func:`linearity.model.params.consistency_problems`)."""
    out = []
    for j, p in enumerate(np.asarray(pi, float).reshape(-1, P.N_PARAMS)):
        eig = float(np.linalg.eigvalsh(P.pseudo_inertia(p))[0])
        out.append({"link": link_names[j], "mass": float(p[9]), "negative_mass": bool(p[9] < 0),
                    "pseudo_inertia_min_eig": eig, "problems": P.consistency_problems(p)})
    return out


def full_least_squares(reg: Regression) -> np.ndarray:
    """The report's regression ``τ = K Ψ`` (eq. 4.14) on all 10N parameters, without the
    reduction to base parameters: minimum-norm least squares (pseudo-inverse), SI units.
    Ill-posed by construction (parameters that never appear come out 0, grouped ones are split
    arbitrarily); shown only to compare with the report."""
    R, qy = _reduce(reg.W_full, reg.y)
    pi, *_ = np.linalg.lstsq(R, qy, rcond=np.finfo(float).eps * max(reg.W_full.shape))
    return pi


# --------------------------------------------------------------------------- consistent LS
@dataclass
class ConsistentEstimate:
    """Outcome of :func:`consistent_least_squares` (arrays in SI units)."""

    pi: np.ndarray
    beta: np.ndarray
    names: list[str]
    links: list[dict]
    cost: float
    cost_plain: float
    status: str
    success: bool
    prior: str

    def to_dict(self) -> dict:
        return {"pi": self.pi.tolist(), "beta": self.beta.tolist(), "names": list(self.names),
                "links": self.links, "cost": self.cost, "cost_plain": self.cost_plain,
                "status": self.status, "success": self.success, "prior": self.prior}


def _prior(prior: str | np.ndarray, robot, terms: tuple, nf: int) -> tuple[np.ndarray, str]:
    """The prior π (inertial and actuator terms, nf) and its name: "model", "zero" or "given"."""
    if isinstance(prior, str):
        if prior == "model":
            from .regressor import reference_terms
            return np.concatenate([robot.pi, reference_terms(robot, terms)]), "model"
        if prior == "zero":
            return np.zeros(nf), "zero"
        raise UserError(f"unknown prior '{prior}'; use 'model' or 'zero'")
    return np.asarray(prior, float).reshape(nf), "given"


def _factor_constraints(x, Ls, n: int):
    """``J_j(π) − L_j L_jᵀ = 0`` for every link j (the upper triangle of the 4×4 pseudo-inertia
    against its Cholesky-type factor ``L_j``, so ``J_j ⪰ 0``), as one CasADi column."""
    import casadi as ca

    from ..model.validity import lower_from_vector, pseudo_inertia_expr
    g = []
    for j in range(n):
        p = [x[10 * j + k] for k in range(10)]
        L = lower_from_vector([Ls[10 * j + k] for k in range(10)])
        J = pseudo_inertia_expr(p)
        for a in range(4):
            for b in range(a, 4):
                llt = sum(L[a][k] * L[b][k] for k in range(4) if k <= min(a, b))
                g.append(J[a][b] - llt)
    return ca.vertcat(*g)


def consistent_least_squares(reg: Regression, robot, weights=None, prior: str | np.ndarray = "model",
                             reg_weight: float = 1e-6, tol: float = 1e-10,
                             max_iter: int = 500) -> ConsistentEstimate:
    """Least squares on the full π with every link's pseudo-inertia ⪰ 0 (module docstring).

    ``weights``: per-joint row weights (e.g. ``1/σ_k`` of a WLS estimate; default those of
    ``reg``); ``prior``: ``"model"`` (the robot's own π), ``"zero"`` or a 10N vector;
    ``reg_weight``: λ relative to the largest eigenvalue of the data term."""
    import casadi as ca

    from ..model.validity import initial_factor

    n = robot.n
    bp = reg.bp
    n_in = 10 * n
    nf = bp.n_full                       # 10N inertial + the actuator terms of reg.terms
    terms = tuple(getattr(reg, "terms", ()) or ())
    if weights is not None:
        reg = reg.with_weights(weights)
    w = reg.weights[reg.joint]
    Wf = reg.W_full * w[:, None]
    y = reg.y * w
    yy = float(y @ y) or 1.0
    G = Wf.T @ Wf / yy
    c = Wf.T @ y / yy
    pi_prior, prior_name = _prior(prior, robot, terms, nf)
    # Null space of K (directions the data never see).
    _, sk, Vt = np.linalg.svd(bp.K)
    rank = int(np.sum(sk > 1e-10 * sk[0]))
    Nk = Vt[rank:].T
    lam = reg_weight * max(float(np.linalg.eigvalsh(G)[-1]), 1e-300)
    # Plain LS cost (lower bound for the constrained one).
    Rb, qb = _reduce(Wf[:, bp.base_index], y)
    beta0, *_ = np.linalg.lstsq(Rb, qb, rcond=None)
    r0 = y - Wf[:, bp.base_index] @ beta0
    cost_plain = float(r0 @ r0) / yy

    x = ca.SX.sym("pi", nf)
    Ls = ca.SX.sym("L", 10 * n)
    # friction and armature: Fv, Fc, Ia >= 0 (the offset has either sign)
    f = ca.mtimes([x.T, G, x]) - 2 * ca.dot(ca.DM(c), x) + 1.0
    d = ca.mtimes(ca.DM(Nk.T), x - ca.DM(pi_prior))
    f = f + lam * ca.dot(d, d)
    g = _factor_constraints(x, Ls, n)
    # start: the plain estimate with the prior's null-space part, factors regularised
    pi0 = implied_parameters(bp, beta0, pi_prior)
    l0 = np.concatenate([initial_factor(pi0[10 * j:10 * j + 10], 0.0) for j in range(n)])
    lbx = -np.inf * np.ones(nf + 10 * n)
    for j in range(n):
        for k in (0, 2, 5, 9):
            lbx[nf + 10 * j + k] = 0.0
    for ti, t in enumerate(terms):
        if t != "offset":
            sl = slice(n_in + ti * n, n_in + (ti + 1) * n)
            lbx[sl] = 0.0
            pi0[sl] = np.maximum(pi0[sl], 0.0)
    solver = ipopt.nlp_solver("consistent_ls", ca.vertcat(x, Ls), f, g,
                              {"ipopt.tol": tol, "ipopt.max_iter": max_iter})
    sol, info = ipopt.run(solver, x0=np.concatenate([pi0, l0]), lbx=lbx, ubx=np.inf, lbg=0.0, ubg=0.0)
    z = np.asarray(sol["x"]).reshape(-1)
    pi = z[:nf]
    r = y - Wf @ pi
    links = link_report(pi[:n_in], robot.link_names)
    ok = info.success and all(l["pseudo_inertia_min_eig"] >= -1e-9 * max(1.0, abs(l["mass"]))
                                                  for l in links)
    return ConsistentEstimate(pi=pi, beta=bp.K @ pi, names=list(bp.names), links=links,
                              cost=float(r @ r) / yy, cost_plain=cost_plain,
                              status=info.status, success=ok, prior=prior_name)
