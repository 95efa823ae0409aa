"""One identification run end to end: data → base regressor → estimates → checks.

Shared by ``linearity identify`` and ``studies/odtu_aselsan_identification.py``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._util.errors import UserError
from ..dynamics.baseparams import BaseParameters, base_parameters
from .data import Measurements, synthetic
from .excitation import ExcitationResult, constant_velocity, joint_limits, optimise_fourier
from .regressor import TERM_PREFIX, build_regression, check_terms, extended_base
from .solve import (
    ConsistentEstimate,
    Estimate,
    consistent_least_squares,
    full_least_squares,
    implied_parameters,
    least_squares,
    link_report,
    prediction_rms,
)

EXCITATIONS = ("fourier", "constant-velocity")


@dataclass
class Identification:
    """Result of :func:`identify`. ``reference_beta``: the model's own base parameters (the
    truth for simulated data, the CAD prior for measured data)."""

    robot: str
    bp: BaseParameters
    estimate: Estimate
    reference_beta: np.ndarray
    reference_is_truth: bool
    holdout_rms: np.ndarray | None
    holdout_rms_reference: np.ndarray | None
    n_train: int
    n_test: int
    implied_links: list[dict]
    report_style_masses: list[float]
    consistent: ConsistentEstimate | None = None
    consistent_holdout_rms: np.ndarray | None = None
    data_meta: dict = field(default_factory=dict)
    excitation: dict | None = None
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
        """Per joint ``{joint, Fv, Fv_std, Fc, Fc_std, offset, offset_std, armature,
        armature_std}`` (N·m·s/rad, N·m, N·m, kg·m²) from the plain estimate, with the truth
        (simulated) or model values under ``reference``; a term not identified, or grouped into
        another base parameter (then ``*_grouped_in`` names it), is None.  None without terms."""
        if not self.terms:
            return None
        est, bp = self.estimate, self.bp
        keys = {"viscous": "Fv", "coulomb": "Fc", "offset": "offset", "armature": "armature"}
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

    def __str__(self) -> str:
        est = self.estimate
        worst = float(np.max(np.abs(self.error)) / max(np.max(np.abs(self.reference_beta)), 1e-300))
        return (f"identification of {self.robot}: {self.bp.rank} base parameters from {self.n_train} samples, "
                f"condition number {est.cond:.4g}" + (" (ill-conditioned)" if est.ill_conditioned else "")
                + f", largest error {100 * worst:.3g} % of the largest parameter")

    def to_dict(self) -> dict:
        est = self.estimate
        d = {"model": self.robot, "n_train_samples": self.n_train, "n_test_samples": self.n_test,
             "n_base_parameters": self.bp.rank, "base_parameters": list(self.bp.names),
             "combinations": {k: dict(v) for k, v in self.bp.combinations.items()},
             "condition_number": est.cond, "condition_number_scaled": est.cond_scaled,
             "ill_conditioned": est.ill_conditioned, "flags": list(est.flags),
             "estimate": est.to_dict(),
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
             "consistent": None if self.consistent is None else self.consistent.to_dict(),
             "consistent_holdout_rms": (None if self.consistent_holdout_rms is None
                                        else self.consistent_holdout_rms.tolist()),
             "plain_physically_feasible": self.feasible(),
             "chi2_increase_consistent": None if self.consistent is None else self.chi2_increase(),
             "data": self.data_meta, "excitation": self.excitation,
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


def identify(robot, data: Measurements, bp: BaseParameters | None = None, holdout: float = 0.25,
             weighted: bool = False, sigma=None, consistent: bool = False, prior="model",
             reference_is_truth: bool = False, cutoff: float | None = None,
             excitation: dict | None = None, progress=None, terms=()) -> Identification:
    """Identify the base parameters of ``robot`` from ``data`` (rates estimated if missing),
    holding out the last ``holdout`` fraction of the samples (in time) for validation.

    ``terms``: actuator terms identified alongside (``viscous``, ``coulomb``, ``offset``,
    ``armature``); their reference values come from ``robot.actuators``."""
    from ..model.actuators import for_robot
    terms = check_terms(terms)
    bp = base_parameters(robot) if bp is None else bp
    if terms and bp.n_full == 10 * robot.n:
        bp = extended_base(robot, bp, terms)
    ref_theta = np.concatenate([robot.pi, for_robot(robot).vector(terms)])
    if data.n_joints != robot.n:
        raise UserError(f"the data have {data.n_joints} joints; {robot.name} has {robot.n}")
    full = data.complete(cutoff=cutoff)
    if not 0 <= holdout < 1:
        raise UserError(f"--holdout must be in [0, 1), got {holdout}")
    train, test = full.split(1 - holdout) if holdout > 0 else (full, None)
    if progress:
        progress(f"regressor: {train.n_samples} samples x {robot.n} joints, {bp.rank} base parameters")
    reg = build_regression(robot, train.q, train.v, train.a, train.tau, bp, terms=terms)
    est = least_squares(reg, weighted=weighted, sigma=sigma)
    ref_beta = bp.beta(ref_theta)
    h_rms = h_ref = c_rms = None
    reg_t = None
    if test is not None:
        reg_t = build_regression(robot, test.q, test.v, test.a, test.tau, bp, terms=terms, check=False)
        h_rms = prediction_rms(reg_t, est.beta)
        h_ref = prediction_rms(reg_t, ref_beta)
    n_in = 10 * robot.n
    implied = link_report(implied_parameters(bp, est.beta, ref_theta)[:n_in], robot.link_names)
    for mine, model_link in zip(implied, link_report(robot.pi, robot.link_names)):
        mine["inconsistent_in_model"] = bool(model_link["problems"])
    masses = full_least_squares(reg)[:n_in][9::10].tolist()
    cons = None
    if consistent:
        if progress:
            progress("consistent least squares (IPOPT, pseudo-inertia >= 0 per link)")
        w = 1.0 / est.sigma_joint if weighted else None
        cons = consistent_least_squares(reg, robot, weights=w, prior=prior)
        if reg_t is not None:
            c_rms = prediction_rms(reg_t, cons.beta)
    return Identification(robot=robot.name, bp=bp, estimate=est, reference_beta=ref_beta,
                          reference_is_truth=reference_is_truth, holdout_rms=h_rms,
                          holdout_rms_reference=h_ref, n_train=train.n_samples,
                          n_test=0 if test is None else test.n_samples, implied_links=implied,
                          report_style_masses=masses, consistent=cons, consistent_holdout_rms=c_rms,
                          data_meta=dict(full.meta, source=full.source), excitation=excitation,
                          test=test, raw=data, _ref_pi=robot.pi, terms=terms,
                          joint_names=list(robot.joint_names))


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
