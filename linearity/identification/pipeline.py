"""One identification run end to end: data → base regressor → estimates → checks.

Shared by ``linearity identify`` and ``studies/odtu_aselsan_identification.py``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._util.errors import UserError
from .._util.result import Result
from ..dynamics.baseparams import BaseParameters, base_parameters
from . import solve as S
from .data import DEFAULT_MAX_GAP, Measurements, stack
from .excitation import ExcitationResult, constant_velocity, joint_limits, optimise_fourier
from .regressor import TERM_PREFIX, FrictionShape, build_regression, check_terms, extended_base, reference_terms
from .simulated import synthetic
from .validation import validation_report

EXCITATIONS = ("fourier", "constant-velocity")


@dataclass
class Identification(Result):
    """Result of :func:`identify`. ``reference_beta``: the model's own base parameters (the
    truth for simulated data, the CAD prior for measured data)."""

    text_renderer = "linearity.present.text:identification_text"

    robot: str
    bp: BaseParameters
    estimate: S.Estimate
    reference_beta: np.ndarray
    reference_is_truth: bool
    holdout_rms: np.ndarray | None
    holdout_rms_reference: np.ndarray | None
    n_train: int
    n_test: int
    implied_links: list[dict]
    report_style_masses: list[float]
    consistent: S.ConsistentEstimate | None = None
    consistent_holdout_rms: np.ndarray | None = None
    data_meta: dict = field(default_factory=dict)
    excitation: dict | None = None
    #: per ``--validate`` file: ``{file, samples, samples_read, ols, consistent, reference}``
    #: (each :func:`.validation.metrics`), :func:`.validation.validation_report`; or None.
    validation: list | None = None
    #: the same figures on the held-out samples, or None.
    holdout: dict | None = None
    #: the friction shape used (widths found or given), or None.
    friction_shape: dict | None = None
    #: other friction models fitted (OLS) on the same data, compared on the validation files.
    friction_comparison: list | None = None
    #: a declared payload (``--payload``), subtracted as known, or None.
    payload: dict | None = None
    #: the shape object itself and the known π (not serialised).
    shape: FrictionShape | None = field(default=None, repr=False)
    known_pi: np.ndarray | None = field(default=None, repr=False)
    #: the completed validation experiments, for plots; not serialised.
    validation_data: list = field(default_factory=list, repr=False)
    #: the held-out samples (rates completed), for plots; not serialised.
    test: Measurements | None = field(default=None, repr=False)
    #: the data as given (before rate estimation and splitting); not serialised.
    raw: Measurements | None = field(default=None, repr=False)
    #: the model's full π (report order, SI).
    _ref_pi: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    #: actuator terms identified with the inertial parameters (:data:`.regressor.TERMS`).
    terms: tuple = ()
    joint_names: list = field(default_factory=list)

    def friction(self) -> list[dict] | None:
        """Per joint ``{joint, Fv, Fv_std, Fc, Fc_std, Fst, Fst_std, offset, offset_std, armature,
        armature_std}`` (N·m·s/rad, N·m, N·m, N·m, kg·m²; Fst the Stribeck excess) from the plain
        estimate, with the truth (simulated) or model values under ``reference``; a term not identified, or grouped into
        another base parameter (then ``*_grouped_in`` names it), is None.  None without terms."""
        if not self.terms:
            return None
        est, bp = self.estimate, self.bp
        keys = {"viscous": "Fv", "coulomb": "Fc", "stribeck": "Fst", "offset": "offset", "armature": "armature"}
        rows = []
        for k, jn in enumerate(self.joint_names):
            row: dict = {"joint": jn}
            ref: dict = {}
            for t, key in keys.items():
                row[key] = row[f"{key}_std"] = None
                if t not in self.terms:
                    continue
                nm = f"{TERM_PREFIX[t]}{k + 1}"
                if nm in bp.names:
                    i = bp.names.index(nm)
                    row[key], row[f"{key}_std"] = float(est.beta[i]), float(est.std[i])
                    ref[key] = float(self.reference_beta[i])
                else:
                    row[f"{key}_grouped_in"] = next((b for b, comb in bp.combinations.items() if nm in comb), None)
            row["reference"] = ref
            rows.append(row)
        return rows

    @property
    def reference_masses(self) -> list[float]:
        """Link masses of the model (truth when simulated), kg."""
        return self._ref_pi[9::10].tolist()

    @property
    def error(self) -> np.ndarray:
        return self.estimate.beta - self.reference_beta

    @property
    def z(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.error / self.estimate.std

    def feasible(self) -> bool | None:
        """Can a physically consistent π reproduce the plain estimate's fit? (None if not run.)
        True when the constrained cost exceeds the plain one by < 1 in χ² units."""
        if self.consistent is None:
            return None
        return self.chi2_increase() < 1.0

    def chi2_increase(self) -> float:
        """Increase of the weighted residual sum of squares, in units of the plain estimate's
        residual variance, from the plain to the consistent estimate."""
        c = self.consistent
        if c is None:
            return float("nan")
        dof = max(self.estimate.dof, 1)
        s2 = c.cost_plain / dof
        return float((c.cost - c.cost_plain) / s2) if s2 > 0 else float("inf")

    def _per_estimate(self, label: str) -> tuple[list, dict | None]:
        """The ``validation`` list and ``holdout`` figures of one estimate (``ols`` …)."""
        val = [{"file": v["file"], "samples_read": v["samples_read"], **v[label]}
               for v in (self.validation or []) if label in v]
        hold = None if self.holdout is None or label not in self.holdout else \
            {"samples": self.holdout["samples"], **self.holdout[label]}
        return val, hold

    def to_dict(self) -> dict:
        est = self.estimate
        est_d = est.to_dict()
        est_d["validation"], est_d["holdout"] = self._per_estimate("ols")
        cons_d = None
        if self.consistent is not None:
            cons_d = self.consistent.to_dict()
            cons_d["validation"], cons_d["holdout"] = self._per_estimate("consistent")
        d = {"model": self.robot, "n_train_samples": self.n_train, "n_test_samples": self.n_test,
             "n_base_parameters": self.bp.rank, "base_parameters": list(self.bp.names),
             "combinations": {k: dict(v) for k, v in self.bp.combinations.items()},
             "condition_number": est.cond, "condition_number_scaled": est.cond_scaled,
             "ill_conditioned": est.ill_conditioned, "flags": list(est.flags),
             "estimate": est_d,
             "reference": {"beta": self.reference_beta.tolist(),
                           "kind": "true (simulated)" if self.reference_is_truth else "model (prior)"},
             "error": self.error.tolist(), "error_over_std": self.z.tolist(),
             "max_relative_error": float(np.max(np.abs(self.error)) / max(np.max(np.abs(self.reference_beta)), 1e-300)),
             "holdout_rms": None if self.holdout_rms is None else self.holdout_rms.tolist(),
             "holdout_rms_reference": (None if self.holdout_rms_reference is None
                                       else self.holdout_rms_reference.tolist()),
             "implied_links": self.implied_links,
             "report_style_masses": self.report_style_masses,
             "reference_masses": self.reference_masses,
             "consistent": cons_d,
             "consistent_holdout_rms": (None if self.consistent_holdout_rms is None
                                        else self.consistent_holdout_rms.tolist()),
             "plain_physically_feasible": self.feasible(),
             "chi2_increase_consistent": None if self.consistent is None else self.chi2_increase(),
             "data": self.data_meta, "excitation": self.excitation, "validation": self.validation,
             "holdout": self.holdout, "friction_shape": self.friction_shape,
             "friction_comparison": self.friction_comparison, "payload": self.payload,
             "terms": list(self.terms), "friction": self.friction()}
        return d


def make_excitation(robot, kind: str, bp: BaseParameters, duration: float, harmonics: int = 5,
                    period: float = 10.0, vmax=None, amax=None, seed: int = 0, starts: int = 3,
                    maxiter: int = 80, progress=None):
    """The reference to simulate: an optimised Fourier series (:func:`optimise_fourier`) or the
    report's constant-velocity sweep.  Returns ``(reference, info dict)``."""
    lim = joint_limits(robot, vmax=vmax, amax=amax)
    if kind == "fourier":
        res: ExcitationResult = optimise_fourier(robot, bp, harmonics=harmonics, period=period,
                                                 limits=lim, seed=seed, starts=starts,
                                                 maxiter=maxiter, progress=progress)
        return res.trajectory, {"kind": kind, **res.to_dict()}
    if kind == "constant-velocity":
        ref = constant_velocity(robot, duration, lim)
        return ref, {"kind": kind, "limits": lim.to_dict(), **ref.describe()}
    raise UserError(f"unknown excitation '{kind}'; choose {' or '.join(EXCITATIONS)}")


def identify(robot, data, bp: BaseParameters | None = None, holdout: float = 0.25,
             weighted: bool = False, sigma=None, consistent: bool = False, prior="model",
             reference_is_truth: bool = False, cutoff: float | None = None,
             excitation: dict | None = None, progress=None, terms=(), rate: float | None = None,
             max_gap: float | None = DEFAULT_MAX_GAP, validate=None, shape: FrictionShape | None = None,
             smooth: bool = False, width_given: bool = False, decimate: int | None = None,
             known_pi=None, compare: bool = True) -> Identification:
    """Identify the base parameters of ``robot`` from ``data`` (one :class:`Measurements` or a
    sequence of experiments), holding out the last ``holdout`` fraction of each experiment's
    samples (in time) for validation.

    Each experiment is completed on its own (:meth:`Measurements.complete`: resampled onto a
    uniform grid of ``rate`` Hz when its time stamps are irregular, refused for a step longer
    than ``max_gap`` median steps, rates estimated by filtering when missing, every
    ``decimate``-th sample kept, default all), then they are stacked.  ``validate``: further
    experiments (one or a list) whose torques are predicted, every sample counted
    (:attr:`Identification.validation`).  ``terms``: actuator terms identified alongside
    (``viscous``, ``coulomb``, ``stribeck``, ``offset``, ``armature``); ``shape``: the friction
    shape (:class:`.regressor.FrictionShape`), its widths searched from the data when
    ``smooth`` without ``width_given`` and for the Stribeck term (:mod:`.friction`);
    ``known_pi``: a declared payload's 10N π, its torques subtracted; ``compare``: fit the
    simpler friction models too and compare them on the validation files."""
    terms = check_terms(terms)
    bp = base_parameters(robot) if bp is None else bp
    if terms and bp.n_full == 10 * robot.n:
        bp = extended_base(robot, bp, terms)
    ref_theta = np.concatenate([robot.pi, reference_terms(robot, terms)])
    experiments = [data] if isinstance(data, Measurements) else list(data)
    vals = [] if validate is None else ([validate] if isinstance(validate, Measurements) else list(validate))
    for m in experiments + vals:
        if m.n_joints != robot.n:
            raise UserError(f"the data{' of ' + m.source if m.source else ''} have {m.n_joints} "
                            f"joints; {robot.name} has {robot.n}")
    if not 0 <= holdout < 1:
        raise UserError(f"--holdout must be in [0, 1), got {holdout}")
    fulls = [m.complete(cutoff=cutoff, rate=rate, max_gap=max_gap, decimate=decimate) for m in experiments]
    parts = [f.split(1 - holdout) if holdout > 0 else (f, None) for f in fulls]
    train = stack([p[0] for p in parts])
    test = stack([p[1] for p in parts]) if holdout > 0 else None
    if progress:
        progress(f"regressor: {train.n_samples} samples x {robot.n} joints, {bp.rank} base parameters")
    reg = build_regression(robot, train.q, train.v, train.a, train.tau, bp, terms=terms,
                           sign_v=train.sign_v, shape=shape, known_pi=known_pi,
                           column_filter=column_filter(train))
    shape_info = None
    if shape is not None and terms:
        from .friction import search_widths
        shape, shape_info = search_widths(reg, train, shape, smooth, width_given)
        if shape_info["searched"]:
            if progress:
                progress("friction widths from the data: " + ", ".join(
                    f"{k} {shape_info[k]:.4g} rad/s" for k in shape_info["searched"]))
            reg = build_regression(robot, train.q, train.v, train.a, train.tau, bp, terms=terms,
                                   sign_v=train.sign_v, shape=shape, known_pi=known_pi,
                           column_filter=column_filter(train))
    est = S.least_squares(reg, weighted=weighted, sigma=sigma)
    ref_beta = bp.beta(ref_theta)
    n_in = 10 * robot.n
    implied = S.link_report(S.implied_parameters(bp, est.beta, ref_theta)[:n_in], robot.link_names)
    for mine, model_link in zip(implied, S.link_report(robot.pi, robot.link_names)):
        mine["inconsistent_in_model"] = bool(model_link["problems"])
    masses = S.full_least_squares(reg)[:n_in][9::10].tolist()
    cons = None
    if consistent:
        if progress:
            progress("consistent least squares (IPOPT, pseudo-inertia >= 0 per link)")
        w = 1.0 / est.sigma_joint if weighted else None
        cons = S.consistent_least_squares(reg, robot, weights=w, prior=prior)
    betas = {"ols": est.beta, "consistent": None if cons is None else cons.beta, "reference": ref_beta}
    hold = h_rms = h_ref = c_rms = None
    if test is not None:
        hold = validation_report(robot, test, bp, terms, betas, shape, known_pi)
        h_rms, h_ref = np.array(hold["ols"]["rms"]), np.array(hold["reference"]["rms"])
        c_rms = None if cons is None else np.array(hold["consistent"]["rms"])
    vfulls = [v.complete(cutoff=cutoff, rate=rate, max_gap=max_gap) for v in vals]
    val = [validation_report(robot, vf, bp, terms, betas, shape, known_pi,
                             n_read=v.meta.get("n_rows_read", v.n_samples))
           for v, vf in zip(vals, vfulls)] or None
    comparison = None
    if compare and vfulls and terms:
        comparison = compare_friction(robot, train, vfulls, terms, shape, known_pi,
                                      {"chosen": est.beta}, bp)
    return Identification(robot=robot.name, bp=bp, estimate=est, reference_beta=ref_beta,
                          reference_is_truth=reference_is_truth, holdout_rms=h_rms,
                          holdout_rms_reference=h_ref, n_train=train.n_samples,
                          n_test=0 if test is None else test.n_samples, implied_links=implied,
                          report_style_masses=masses, consistent=cons, consistent_holdout_rms=c_rms,
                          data_meta=data_meta(fulls), excitation=excitation, validation=val,
                          holdout=hold, friction_shape=shape_info, friction_comparison=comparison,
                          shape=shape, known_pi=None if known_pi is None else np.asarray(known_pi, float),
                          validation_data=vfulls, test=test,
                          raw=experiments[0] if len(experiments) == 1 else stack(experiments),
                          _ref_pi=robot.pi, terms=terms, joint_names=list(robot.joint_names))


#: The friction models compared side by side (label, terms, smooth?, deadband?).
COMPARED = (("none", (), False, False), ("viscous+coulomb+offset", ("viscous", "coulomb", "offset"), False, False),
            ("viscous+smooth+offset", ("viscous", "coulomb", "offset"), True, False),
            ("viscous+smooth+stribeck+offset", ("viscous", "coulomb", "stribeck", "offset"), True, False))


def compare_friction(robot, train: Measurements, vfulls: list, terms, shape, known_pi, chosen: dict,
                     bp_chosen) -> list:
    """OLS fits of the friction models of :data:`COMPARED` (and the chosen one) on ``train``,
    each scored on every validation experiment: ``[{model, files: [{file, nrmse}]}]``.  The
    smooth and Stribeck widths are those of the chosen model when it is smooth (found or
    given), else searched for each model."""
    from .friction import search_widths
    out = []
    bp0 = base_parameters(robot)
    for label, listed, smooth, _ in COMPARED:
        tms = check_terms(listed)
        bpk = extended_base(robot, bp0, tms) if tms else bp0
        reuse = shape is not None and shape.width is not None     # the chosen model's widths
        width = shape.width if (reuse and shape is not None) else 1e-2
        shp = FrictionShape(width=width if smooth else None,
                            stribeck=shape.stribeck if shape is not None else FrictionShape().stribeck)
        reg = build_regression(robot, train.q, train.v, train.a, train.tau, bpk, terms=tms,
                               sign_v=train.sign_v, shape=shp, known_pi=known_pi, check=False,
                               column_filter=column_filter(train))
        if not reuse and (smooth or "stribeck" in tms):
            shp, _ = search_widths(reg, train, shp, smooth, False)
            reg = build_regression(robot, train.q, train.v, train.a, train.tau, bpk, terms=tms,
                                   sign_v=train.sign_v, shape=shp, known_pi=known_pi, check=False,
                               column_filter=column_filter(train))
        beta = S.least_squares(reg).beta
        out.append({"model": label, "files": [
            {"file": v.source, "nrmse": validation_report(robot, v, bpk, tms, {"m": beta}, shp,
                                                          known_pi)["m"]["nrmse"]} for v in vfulls]})
    out.append({"model": "chosen (" + "+".join(terms) + (", deadband" if shape is not None and
                                                          shape.deadband else "") + ")",
                "files": [{"file": v.source, "nrmse": validation_report(
                    robot, v, bp_chosen, terms, {"m": chosen["chosen"]}, shape, known_pi)["m"]["nrmse"]}
                    for v in vfulls]})
    return out


def column_filter(m: Measurements):
    """``m.filter_column`` when ``m`` was filtered (the nonlinear friction columns are then
    filtered like τ), else None."""
    return m.filter_column if m.filtering else None


def data_meta(fulls: list[Measurements]) -> dict:
    """The ``data`` entry of the JSON: the (single) experiment's metadata, its ``source``
    (several joined by commas), ``experiments`` (one metadata dict each) and ``resampled``
    (None, or the grid rate of the first resampled experiment and every resampling)."""
    exps: list[dict[str, Any]] = [dict(f.meta, source=f.source, n_samples=f.n_samples) for f in fulls]
    for e in exps:
        e.setdefault("resampled", None)
    res = [e["resampled"] for e in exps if e["resampled"]]
    out = dict(exps[0]) if len(exps) == 1 else {}
    out.update(source=", ".join(f.source for f in fulls), experiments=exps,
               resampled=None if not res else {"method": res[0]["method"], "rate_hz": res[0]["rate_hz"],
                                               "experiments": res})
    return out


def simulated_identification(robot, excitation: str = "fourier", duration: float = 20.0,
                             dt: float = 0.01, noise_tau=0.05, noise_q=0.0, seed: int = 0,
                             positions_only: bool = False, bp: BaseParameters | None = None,
                             trajectory=None, **kw) -> Identification:
    """Simulate ``robot`` on an excitation, add noise, identify (:func:`identify`).

    ``trajectory``: reuse a reference (e.g. an optimised one) instead of building one; other
    keywords go to :func:`make_excitation` (``harmonics, period, vmax, amax, starts, maxiter``)
    or :func:`identify` (``holdout, weighted, consistent, prior, cutoff, progress``)."""
    bp = base_parameters(robot) if bp is None else bp
    ex_keys = {"harmonics", "period", "vmax", "amax", "starts", "maxiter"}
    ex_kw = {k: kw.pop(k) for k in list(kw) if k in ex_keys}
    progress = kw.get("progress")
    if trajectory is None:
        if progress:
            progress(f"excitation: {excitation}")
        trajectory, info = make_excitation(robot, excitation, bp, duration, seed=seed,
                                           progress=progress, **ex_kw)
    else:
        info = {"kind": "given", **trajectory.describe()}
    if progress:
        progress(f"simulating {duration:g} s (computed torque, dt {dt:g} s)")
    data = synthetic(robot, trajectory, duration, dt, noise_tau=noise_tau, noise_q=noise_q, seed=seed)
    if positions_only:  # the rates are estimated from the noisy positions inside identify()
        data = Measurements(data.t, data.q, data.tau, source=data.source,
                            meta=dict(data.meta, positions_only=True))
    return identify(robot, data, bp=bp, reference_is_truth=True, excitation=info, **kw)
