"""The stacked observation matrix of inertial-parameter identification (report eq. 4.13–4.14).

The report (ch. 4, after Atkeson, An & Hollerbach 1986) writes the Newton–Euler equations
linear in the 10 parameters of each link, ``w_kk = A_k Φ_k`` (eq. 4.7), propagates them to
every joint (eq. 4.12–4.13) and keeps only the joint-axis components, ``τ = K Ψ`` (eq. 4.14).
Here the same joint-axis rows come from :func:`linearity.model.regressor.report_regressor`
(``τ = Y(q, q̇, q̈) π``, π in report order), stacked over the M samples:

    y = [τ(t_1); …; τ(t_M)]  (M·N),     W = [Y(t_1); …; Y(t_M)]  (M·N × 10N),

rows ordered sample by sample (joint 1 … N of sample 1, then sample 2, …).

``W`` itself is rank deficient for every data set (parameters that never appear, and those
that only act in groups, report eq. 2.18–2.19), so the problem is reduced to the base
parameters ``β = K π`` of :func:`linearity.dynamics.baseparams.base_parameters`: ``W π = W_B β`` with
``W_B = W[:, base_index]``.  ``W_B`` has full column rank when the trajectory excites the
robot enough; how well is measured by its condition number.

Springs (``robot.springs``) are known, not identified: their joint torques ``∂U_spring/∂q`` are
subtracted from the measured torques, ``y = τ − ∂U_spring/∂q``.

Actuator terms (``terms``, any of :data:`TERMS`): per joint k the friction law
``τ_f = Fv_k q̇_k + Fc_k sign(q̇_k) + off_k`` and the armature ``Ia_k q̈_k`` are linear in
``ξ = (Fv, Fc, off, Ia)``, so they add columns to W (term by term, joint 1 … N within a term;
column (term, k) is non-zero only in joint k's rows: q̇_k, sign(q̇_k), 1, q̈_k).  The full
parameter vector is ``θ = [π (10N), ξ]`` and :func:`extended_base` extends the base-parameter
reduction to it: a term whose column is a combination of kept ones (the armature of a first
joint about a fixed vertical axis acts exactly like ZZR1; the offset of a vertical prismatic
joint like its mass term) is grouped into them, the others are base parameters of their own.

Weighting: each joint's rows may be divided by that joint's torque-noise standard deviation
``σ_k`` (N·m) so that all rows have unit variance (weighted least squares, Gautier 1997).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._util.errors import UserError
from .._util.inputs import per_joint
from ..dynamics.baseparams import BaseParameters, base_parameters
from ..model.regressor import random_states, report_regressor

#: Actuator terms that can be identified, in column order, with their parameter-name prefixes.
TERMS = ("viscous", "coulomb", "stribeck", "offset", "armature")
TERM_PREFIX = {"viscous": "Fv", "coulomb": "Fc", "stribeck": "Fst", "offset": "off", "armature": "Ia"}
#: Default Stribeck velocity (rad/s) before the search (:func:`.friction.search_widths`).
STRIBECK_VELOCITY = 0.05
#: A joint counts as not moving when max |q̇_k| is below this (rad/s or m/s).
STILL_RATE = 1e-9


@dataclass(frozen=True)
class FrictionShape:
    """The nonlinear shape of the friction columns (:func:`actuator_columns`).

    ``width``: v_s (rad/s) of the smooth Coulomb law ``Fc·tanh(q̇/v_s)``; None: ``Fc·sign(q̇)``
    (or its filtered version).  ``stribeck``: v_st (rad/s) of the Stribeck column
    ``s(q̇)·exp(−(q̇/v_st)²)`` (s the Coulomb column), whose coefficient ``Fst`` is the static
    level above Coulomb.  ``deadband``: below this |q̇| (rad/s) the friction takes whatever the
    static balance needs within ±(Fc + Fst) (a rule of the prediction, :mod:`.validation`);
    None: no such rule."""

    width: float | None = None
    stribeck: float = STRIBECK_VELOCITY
    deadband: float | None = None

    def to_dict(self) -> dict:
        return {"smooth_width": self.width, "stribeck_velocity": self.stribeck,
                "deadband_rate": self.deadband}


@dataclass
class Regression:
    """A stacked identification problem ``y ≈ W_B β`` (optionally row-weighted).

    Attributes
    ----------
    W_full: (M·N, 10N) regressor in the report's parameter order (unweighted).
    W: (M·N, r) base regressor ``W_full[:, bp.base_index]`` (unweighted).
    y: (M·N,) measured joint torques (N·m or N), stacked like the rows.
    joint: (M·N,) 0-based joint index of every row.
    weights: (N,) row weight per joint (1/σ_k), ones when unweighted.
    bp: the base-parameter set.
    n_samples: M.
    """

    W_full: np.ndarray
    W: np.ndarray
    y: np.ndarray
    joint: np.ndarray
    weights: np.ndarray
    bp: BaseParameters
    n_samples: int
    #: actuator terms whose columns follow the 10N inertial ones in ``W_full``.
    terms: tuple = ()
    #: the friction columns' shape (None: sign, default Stribeck velocity).
    shape: FrictionShape | None = None

    @property
    def n_joints(self) -> int:
        return int(self.weights.size)

    def weighted(self) -> tuple[np.ndarray, np.ndarray]:
        """``(diag(w) W_B, diag(w) y)`` with the per-row weights of :attr:`weights`."""
        w = self.weights[self.joint]
        return self.W * w[:, None], self.y * w

    def with_weights(self, weights) -> Regression:
        """The same problem with per-joint weights ``weights`` (N positive numbers)."""
        w = check_weights(weights, self.n_joints)
        return Regression(self.W_full, self.W, self.y, self.joint, w, self.bp, self.n_samples,
                          self.terms, self.shape)


def check_weights(weights, n: int) -> np.ndarray:
    """Joint weights: one number or one per joint, each > 0."""
    return per_joint(weights, n, "joint weights", lower=0.0, strict=True)


def stacked_regressor(robot, Q: np.ndarray, V: np.ndarray, A: np.ndarray) -> np.ndarray:
    """``W`` (M·N × 10N), rows sample by sample, from (M, N) arrays of q, q̇, q̈ (SI)."""
    Q, V, A = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (Q, V, A))
    n = robot.n
    if not (Q.shape == V.shape == A.shape) or Q.shape[1] != n:
        raise UserError(f"q, q̇, q̈ must be (M, {n}) arrays of the same shape, got "
                        f"{Q.shape}, {V.shape}, {A.shape}")
    key = _cache_key(robot, Q, V, A)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit.copy()
    model = robot.model
    data = model.createData()
    out = np.empty((Q.shape[0] * n, 10 * n))
    for k in range(Q.shape[0]):
        out[k * n:(k + 1) * n] = report_regressor(robot, Q[k], V[k], A[k], model, data)
    _CACHE[key] = out.copy()
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    return out


#: The last few stacked regressors, keyed by the robot's kinematics and a digest of the
#: samples: one identification builds the same experiment's regressor for every friction
#: model and estimate it scores.
_CACHE: dict = {}
_CACHE_SIZE = 8


def _cache_key(robot, Q: np.ndarray, V: np.ndarray, A: np.ndarray) -> tuple:
    """A key that changes with the samples' values (SHA-1 of their bytes) and with the model
    (its kinematics and gravity, the link parameters not being used by the regressor)."""
    import hashlib
    h = hashlib.sha1()
    for x in (Q, V, A):
        h.update(np.ascontiguousarray(x, dtype=float).tobytes())
    model = robot.model
    for jp in model.jointPlacements:
        h.update(np.asarray(jp.homogeneous, float).tobytes())
    h.update(np.asarray(model.gravity.linear, float).tobytes())
    h.update(str(model).encode())                                 # joint types and axes
    return (Q.shape, h.hexdigest())


def base_regressor(robot, Q, V, A, bp: BaseParameters | None = None) -> np.ndarray:
    """``W_B`` (M·N × r): the stacked regressor's base columns (``bp`` default: computed)."""
    bp = base_parameters(robot) if bp is None else bp
    return stacked_regressor(robot, Q, V, A)[:, bp.base_index]


def check_terms(terms) -> tuple[str, ...]:
    """Validated actuator terms in :data:`TERMS` order (a comma string or a sequence)."""
    if terms is None:
        return ()
    if isinstance(terms, str):
        terms = [t.strip() for t in terms.split(",") if t.strip()]
    bad = [t for t in terms if t not in TERMS]
    if bad:
        raise UserError(f"unknown friction/actuator term '{bad[0]}'; choose from " + ", ".join(TERMS))
    return tuple(t for t in TERMS if t in terms)


def reference_terms(robot, terms) -> np.ndarray:
    """The model's values of the actuator ``terms`` (``robot.actuators``; the Stribeck excess,
    which no actuator file holds, is 0)."""
    from ..model.actuators import for_robot
    act = for_robot(robot)
    return np.concatenate([np.zeros(0)] + [np.zeros(robot.n) if t == "stribeck" else act.vector([t])
                                           for t in terms])


def term_names(terms, n: int) -> list[str]:
    """``Fv1 … FvN, Fc1 …`` for the given terms."""
    return [f"{TERM_PREFIX[t]}{k + 1}" for t in terms for k in range(n)]


def _smooth(width: float | None):
    return np.sign if width is None else (lambda v: np.tanh(v / width))


def coulomb_column(V, sign_v=None, shape: FrictionShape | None = None, column_filter=None) -> np.ndarray:
    """(M, N) values of the Coulomb column: ``tanh(q̇/v_s)`` with a smooth width, else
    ``sign_v`` (filtered sign) when given, else ``sign(q̇)``.  ``column_filter(f)``: f of the
    unfiltered rates, filtered like τ (:meth:`.data.Measurements.filter_column`)."""
    V = np.atleast_2d(np.asarray(V, float))
    if shape is not None and shape.width is not None:
        if column_filter is not None:
            return column_filter(_smooth(shape.width))
        return np.tanh(V / shape.width)
    return np.sign(V) if sign_v is None else np.atleast_2d(np.asarray(sign_v, float)).reshape(V.shape)


def stribeck_column(V, sign_v=None, shape: FrictionShape | None = None, column_filter=None) -> np.ndarray:
    """(M, N) values of the Stribeck column ``s(q̇)·exp(−(q̇/v_st)²)`` (:class:`FrictionShape`),
    filtered like τ when ``column_filter`` is given."""
    V = np.atleast_2d(np.asarray(V, float))
    vst = STRIBECK_VELOCITY if shape is None else shape.stribeck
    if column_filter is not None:
        s = _smooth(None if shape is None else shape.width)
        return column_filter(lambda v: s(v) * np.exp(-np.square(v / vst)))
    return coulomb_column(V, sign_v, shape) * np.exp(-np.square(V / vst))


def actuator_columns(V, A, terms, sign_v=None, shape: FrictionShape | None = None,
                     column_filter=None) -> np.ndarray:
    """(M·N, T·N) columns of the actuator terms (module docstring), rows sample by sample.
    ``sign_v``: the Coulomb column's values (M, N) when not ``sign(V)`` (filtered data);
    ``shape``: smooth Coulomb width and Stribeck velocity (:class:`FrictionShape`)."""
    V, A = np.atleast_2d(np.asarray(V, float)), np.atleast_2d(np.asarray(A, float))
    m, n = V.shape
    out = np.zeros((m * n, len(terms) * n))
    rows = np.arange(m)[:, None] * n + np.arange(n)[None, :]
    for ti, t in enumerate(terms):
        if t == "coulomb":
            val = coulomb_column(V, sign_v, shape, column_filter)
        elif t == "stribeck":
            val = stribeck_column(V, sign_v, shape, column_filter)
        else:
            val = {"viscous": V, "offset": np.ones_like(V), "armature": A}[t]
        for k in range(n):
            out[rows[:, k], ti * n + k] = val[:, k]
    return out


def extended_base(robot, bp: BaseParameters, terms, n_samples: int = 60, seed: int = 0,
                  rtol: float = 1e-9) -> BaseParameters:
    """``bp`` extended to ``θ = [π, ξ(terms)]`` (module docstring): each term column, in order,
    is kept when independent of the kept columns (random states, as in
    :func:`linearity.dynamics.baseparams.base_parameters`), else grouped into them."""
    terms = check_terms(terms)
    if not terms:
        return bp
    n = robot.n
    rng = np.random.default_rng(seed + 7)
    states = random_states(robot, n_samples, rng)
    model, data = robot.model, robot.model.createData()
    Y = np.vstack([report_regressor(robot, q, v, a, model, data) for q, v, a in states])
    X = actuator_columns(np.array([s[1] for s in states]), np.array([s[2] for s in states]), terms)
    nx = X.shape[1]
    n_in = bp.n_full
    Wk = Y[:, bp.base_index]
    Wk = Wk / np.linalg.norm(Wk, axis=0)
    Qb, _ = np.linalg.qr(Wk)
    kept_x, dep_x = [], []
    for j in range(nx):
        w = X[:, j] / np.linalg.norm(X[:, j])
        r = w - Qb @ (Qb.T @ w)
        r = r - Qb @ (Qb.T @ r)
        if np.linalg.norm(r) > 1e-6:
            kept_x.append(j)
            Qb = np.column_stack([Qb, r / np.linalg.norm(r)])
        else:
            dep_x.append(j)
    xnames = term_names(terms, n)
    names_full = list(bp.param_names) + xnames
    Kin = np.hstack([bp.K, np.zeros((bp.rank, nx))])
    Kx = np.zeros((len(kept_x), n_in + nx))
    Kx[np.arange(len(kept_x)), n_in + np.array(kept_x, dtype=int)] = 1.0
    K = np.vstack([Kin, Kx])
    base_cols = np.concatenate([bp.base_index, n_in + np.array(kept_x, dtype=int)]).astype(int)
    names = list(bp.names) + [xnames[c] for c in kept_x]
    combos: dict[str, dict[str, float]] = {nm: dict(bp.combinations[nm]) for nm in bp.names}
    for j in kept_x:
        combos[xnames[j]] = {xnames[j]: 1.0}
    if dep_x:
        Wb = np.column_stack([Y[:, bp.base_index], X[:, kept_x]])
        Cd, *_ = np.linalg.lstsq(Wb, X[:, dep_x], rcond=None)
        for di, d in enumerate(dep_x):
            for ki in range(Wb.shape[1]):
                c = float(Cd[ki, di])
                if abs(c) * np.linalg.norm(Wb[:, ki]) < 1e-9 * np.linalg.norm(X[:, d]):
                    continue
                c = float(f"{c:.10g}") if abs(float(f"{c:.10g}") - c) <= 1e-11 * abs(c) else c
                K[ki, n_in + d] = c
                combos[names[ki]][xnames[d]] = c
        res = np.abs(Wb @ (K[:, n_in:][:, dep_x]) - X[:, dep_x]).max()
        if res > 1e-8 * max(1.0, np.abs(X).max()):
            raise UserError(f"{robot.name}: cannot group the actuator terms "
                            + ", ".join(xnames[d] for d in dep_x) + " into base parameters")
    from dataclasses import replace
    return replace(bp, n_full=n_in + nx, rank=len(names), names=names,
                   base=list(bp.base) + [xnames[c] for c in kept_x], combinations=combos,
                   dependent=list(bp.dependent) + [xnames[d] for d in dep_x], K=K,
                   base_index=base_cols,
                   dependent_index=np.concatenate([bp.dependent_index, n_in + np.array(dep_x, dtype=int)]).astype(int),
                   param_names=names_full)


def check_motion(robot, V, terms) -> None:
    """A :class:`UserError` naming the first joint whose friction terms the data cannot
    determine: a joint that never moves (all friction columns ≈ 0 or constant), or, for
    Coulomb friction together with an offset, one that moves in one direction only."""
    fr = [t for t in terms if t in ("viscous", "coulomb", "stribeck", "offset")]
    if not fr:
        return
    V = np.atleast_2d(np.asarray(V, float))
    for k in range(robot.n):
        vmax = float(np.abs(V[:, k]).max()) if V.size else 0.0
        if not vmax > STILL_RATE:
            raise UserError(f"joint {k + 1} '{robot.joint_names[k]}' does not move in the data "
                            f"(max |q'| = {vmax:.3g}): its friction ({', '.join(fr)}) is "
                            "unidentifiable; drop --friction or use data that move it")
        reverses = (V[:, k] > STILL_RATE).any() and (V[:, k] < -STILL_RATE).any()
        if ("coulomb" in fr or "stribeck" in fr) and "offset" in fr and not reverses:
            raise UserError(f"joint {k + 1} '{robot.joint_names[k]}' moves in one direction only: "
                            "its Coulomb friction and offset act alike (sign(q') is constant) and "
                            "cannot be separated; drop one of them or use data that reverse it")


def build_regression(robot, Q, V, A, TAU, bp: BaseParameters | None = None,
                     weights=None, terms=(), check: bool = True,
                     keep_all: bool = True, sign_v=None, shape: FrictionShape | None = None,
                     known_pi=None, column_filter=None) -> Regression:
    """The identification problem from samples (rows of ``Q, V, A, TAU``: (M, N), SI units).

    ``bp``: base parameters (default :func:`base_parameters(robot)`, extended to ``terms``);
    ``weights``: per-joint row weights (e.g. ``1/σ_k``), default 1; ``terms``: actuator terms
    identified with the inertial parameters (:data:`TERMS`); ``check``: refuse data that cannot
    determine the friction terms (:func:`check_motion`; off for validation data); every
    sample is kept, at rest too (``keep_all`` is accepted for old callers and ignored: the
    Coulomb column is 0 at rest, and the deadband rule of :mod:`.validation` covers
    stiction); ``sign_v``: the Coulomb column (M, N) when not sign(q̇)
    (:attr:`.data.Measurements.sign_v`); ``shape``: :class:`FrictionShape`; ``known_pi``: a
    known 10N π (a declared payload) whose torques are subtracted from ``TAU``;
    ``column_filter``: the nonlinear friction columns filtered like τ
    (:meth:`.data.Measurements.filter_column`)."""
    terms = check_terms(terms)
    bp = base_parameters(robot) if bp is None else bp
    if terms and bp.n_full == 10 * robot.n:
        bp = extended_base(robot, bp, terms)
    if bp.n_full != 10 * robot.n + len(terms) * robot.n:
        raise UserError(f"the base parameters cover {bp.n_full} parameters; the regression has "
                        f"{10 * robot.n} inertial and {len(terms) * robot.n} actuator ones")
    TAU = np.atleast_2d(np.asarray(TAU, dtype=float))
    if terms and check:
        check_motion(robot, V, terms)
    Wf = stacked_regressor(robot, Q, V, A)
    if terms:
        Wf = np.hstack([Wf, actuator_columns(V, A, terms, sign_v, shape, column_filter)])
    m, n = TAU.shape[0], robot.n
    if TAU.shape != (Wf.shape[0] // n, n):
        raise UserError(f"torques must be an ({Wf.shape[0] // n}, {n}) array, got {TAU.shape}")
    if not (np.isfinite(Wf).all() and np.isfinite(TAU).all()):
        raise UserError("the data contain non-finite values (NaN or inf)")
    springs = list(getattr(robot, "springs", None) or [])
    if springs:  # known spring torques are not identified: τ − ∂U_spring/∂q = Y π
        from ..model.springs import spring_force
        Q2 = np.atleast_2d(np.asarray(Q, dtype=float))
        TAU = TAU - np.array([spring_force(robot, springs, qk) for qk in Q2])
    if known_pi is not None:   # a declared payload: its torques are known, not identified
        TAU = TAU - (Wf[:, :10 * n] @ np.asarray(known_pi, float)).reshape(m, n)
    w = np.ones(n) if weights is None else check_weights(weights, n)
    return Regression(W_full=Wf, W=Wf[:, bp.base_index], y=TAU.reshape(-1),
                      joint=np.tile(np.arange(n), m), weights=w, bp=bp, n_samples=m, terms=terms,
                      shape=shape)


def condition_number(W: np.ndarray, scaled: bool = False) -> float:
    """2-norm condition number ``σ_max/σ_min`` of ``W`` (inf when rank deficient).

    ``scaled``: of the column-normalised matrix (unit-independent; the plain one depends on
    the units of the parameters, here SI)."""
    W = np.asarray(W, dtype=float)
    if scaled:
        nrm = np.linalg.norm(W, axis=0)
        nrm[nrm == 0] = 1.0
        W = W / nrm
    if W.shape[0] > 2 * W.shape[1]:   # same singular values, much cheaper
        W = np.linalg.qr(W, mode="r")   # type: ignore[assignment]  # stubs miss: mode "r" gives R alone
    s = np.linalg.svd(W, compute_uv=False)
    if s.size == 0 or s[-1] <= s[0] * 1e-300 or s[-1] == 0:
        return float("inf")
    return float(s[0] / s[-1])
