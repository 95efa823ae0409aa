"""The Linearity Index of a robot with real springs (docs/springs.md, "Evaluating any spring").

A spring whose pull is ``k_eff · l`` over the whole region (an ideal zero-free-length spring,
or a real part behind a pulley with the nulling cable preset, or a direct part with
``F0 = k l0``, stretched everywhere in the region) keeps the index exact: it is replaced by
its ideal equivalent (:meth:`linearity.model.springs.Spring.ideal`) and the closed form applies.
Any other spring (a free length, initial tension with a direct mount, a part that goes slack
somewhere in the region) changes only ``G``; then

    LE = LE_exact(robot with the exact springs) + Σ_i w_i [E(G_i) − E(G_i^exact)] / V

where the first term is closed form (H, C and the exact part of G) and the correction is
integrated numerically by randomised quasi-Monte Carlo: ``scramblings`` independent scrambled
Sobol sequences of ``points`` configurations each over the region; the estimate is their mean
and the error estimate twice their standard error (≈ 95 %).  Both terms of the correction are
taken at the same configurations, so their sampling errors largely cancel (a control variate).
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from .._util.pin import pin
from .._util.result import Result
from .le import LinearityIndex


@dataclass
class SpringIndex(Result):
    """LE (exact or with a numerical correction) of a robot with real springs."""

    text_renderer = "linearity.present.text:spring_index_text"

    exact: LinearityIndex
    value: float
    error: float
    method: str
    exact_springs: list[str] = field(default_factory=list)
    numeric_springs: list[str] = field(default_factory=list)
    correction: float = 0.0
    notes: list[str] = field(default_factory=list)

    @property
    def is_exact(self) -> bool:
        return not self.numeric_springs

    def to_dict(self) -> dict:
        out = self.exact.to_dict()
        out["LE"] = self.value
        out["springs_evaluation"] = {
            "exact": self.is_exact, "method": self.method, "error_estimate": self.error,
            "exact_part": self.exact.value(), "numeric_correction": self.correction,
            "exact_springs": self.exact_springs, "numeric_springs": self.numeric_springs, "notes": self.notes}
        return out


def split_springs(robot, springs, region, pulley_law: bool = False) -> tuple[list, list, list[str], list[str]]:
    """``(exact, numeric, exact labels, notes)``: each spring as its ideal equivalent where its
    pull is ``k_eff · l`` over the whole ``region``, else as it is (numerical).  ``pulley_law``:
    a pulley mount of radius > 0 is numerical with the pulley's tangent law
    (:func:`linearity.model.pulley.pulley_force`)."""
    from ..model.springs import length_min, proximal_link
    exact, numeric, labels, notes = [], [], [], []
    for s in springs:
        if pulley_law and s.mount == "pulley" and s.pulley_radius > 0:
            numeric.append(s)
            w0 = "centring its length error" if s.wrap_allowance is None else f"{s.wrap_allowance:.4g} m, as built"
            notes.append(f"{s.label}: the pulley's tangent law (radius {s.pulley_radius:g} m, wrap allowance "
                         f"{w0}): evaluated numerically")
            continue
        if s.polynomial:
            exact.append(s)
            labels.append(s.label)
            continue
        lam = s.effective_free_length if s.mount is not None else s.free_length
        if s.mount is None or abs(lam) > 1e-12:
            numeric.append(s)
            continue
        lmin, _ = length_min(robot, proximal_link(robot, s), s.link, s.point_prev, s.point, region)
        if lmin > s.slack_length:
            exact.append(s.ideal())
            labels.append(s.label)
            notes.append(f"{s.label}: a {s.mount} mount stretched over the whole region (shortest line "
                         f"{lmin:.4g} m > {s.slack_length:.4g} m, where it would go slack): pull "
                         f"{s.effective_rate:.6g} N/m × length, exact")
        else:
            numeric.append(s)
            notes.append(f"{s.label}: goes slack in the region (shortest line {lmin:.4g} m ≤ "
                         f"{s.slack_length:.4g} m): evaluated numerically")
    return exact, numeric, labels, notes


def spring_index(robot, region=None, weights=None, h_target: str = "constant", c_target: str = "zero",
                 g_target: str = "constant", engine: str = "auto", progress=None, max_memory=None,
                 points: int = 1024, scramblings: int = 8, seed: int = 0, pulley_law: bool = False) -> SpringIndex:
    """LE of ``robot`` with its springs, exact where it can be (see the module docstring);
    ``pulley_law``: pulley mounts with the pulley's radius (:func:`split_springs`)."""
    from .region import check_region
    reg = check_region(robot, region)
    exact, numeric, labels, notes = split_springs(robot, list(robot.springs), reg, pulley_law)
    rex = copy.copy(robot)
    rex.springs = exact
    li = LinearityIndex(rex, region=reg, weights=weights, h_target=h_target, c_target=c_target,
                        g_target=g_target, engine=engine, progress=progress, max_memory=max_memory)
    if not numeric:
        return SpringIndex(li, li.value(), 0.0, "closed form (exact)", labels, [], 0.0, notes)
    est = _correction(rex, exact, numeric, reg, li.weights.G, g_target == "constant", points, scramblings, seed)
    mean, se = float(np.mean(est)), float(np.std(est, ddof=1) / math.sqrt(len(est)))
    method = (f"H, C and the exact springs' G in closed form; the G terms of {len(numeric)} spring(s) by "
              f"randomised quasi-Monte Carlo ({scramblings} scrambled Sobol sequences × {points} "
              "configurations over the region); error estimate = 2 × their standard error")
    return SpringIndex(li, max(li.value() + mean, 0.0), 2.0 * se, method, labels,
                       [s.label for s in numeric], mean, notes)


def spring_index_levels(robot, pis, region=None, weights=None, h_target: str = "constant", c_target: str = "zero",
                        g_target: str = "constant", points: int = 1024, scramblings: int = 8, seed: int = 0,
                        pulley_law: bool = False) -> list[tuple[float, float]]:
    """:func:`spring_index` of ``robot`` (its springs) with each of the parameter vectors ``pis``
    (e.g. payload levels): ``(LE, error estimate)`` each; the closed-form part is built once."""
    from .region import check_region
    reg = check_region(robot, region)
    exact, numeric, _, _ = split_springs(robot, list(robot.springs), reg, pulley_law)
    rex = copy.copy(robot)
    rex.springs = exact
    li = LinearityIndex(rex, region=reg, weights=weights, h_target=h_target, c_target=c_target, g_target=g_target)
    out = []
    for pi in pis:
        v = float(li.value(np.asarray(pi, float)))
        if not numeric:
            out.append((v, 0.0))
            continue
        r = rex.with_pi(np.asarray(pi, float))
        r.springs = exact
        est = _correction(r, exact, numeric, reg, li.weights.G, g_target == "constant", points, scramblings, seed)
        out.append((max(v + float(np.mean(est)), 0.0), 2.0 * float(np.std(est, ddof=1) / math.sqrt(len(est)))))
    return out


def _numeric_force(robot, numeric, region):
    """The generalized force of the numerical springs at the rows of ``Q``: the real law
    (:func:`~linearity.model.springs.spring_force`), a pulley mount of radius > 0 with the
    pulley's tangent law and the wrap allowance that centres its length error over ``region``
    (:func:`~linearity.model.pulley.wrap_allowance`)."""
    from ..model.pulley import pulley_forces, wrap_allowance
    from ..model.springs import spring_force
    pul = [s for s in numeric if s.mount == "pulley" and s.pulley_radius > 0]
    rest = [s for s in numeric if not (s.mount == "pulley" and s.pulley_radius > 0)]
    w0 = [wrap_allowance(robot, s, region) for s in pul]

    def forces(Q: np.ndarray) -> np.ndarray:
        """(S, N) at the rows of ``Q``: the pulleys' cable law at all rows at once."""
        f = np.array([spring_force(robot, rest, q) for q in Q]) if rest else np.zeros((len(Q), robot.n))
        for s, w in zip(pul, w0):
            f = f + pulley_forces(robot, s, Q, w)
        return f
    return forces


def _correction(robot, exact, numeric, region, wG, centred: bool, points: int, scramblings: int,
                seed: int) -> np.ndarray:
    """One estimate per scrambling of ``Σ_i w_i [E(G_i) − E(G_i^exact)] / V`` (see module)."""
    from scipy.stats import qmc

    from ..model.springs import spring_force
    model = robot.model
    data = model.createData()
    m = int(2 ** math.ceil(math.log2(max(points, 2))))
    out = []
    force = _numeric_force(robot, numeric, region)
    for r in range(scramblings):
        u = qmc.Sobol(robot.n, scramble=True, seed=seed + r).random(m)
        Q = region[:, 0] + u * (region[:, 1] - region[:, 0])
        Ge = np.empty((m, robot.n))
        for t, q in enumerate(Q):
            Ge[t] = pin.computeGeneralizedGravity(model, data, q)
            if exact:
                Ge[t] += spring_force(robot, exact, q)
        Gn = force(Q)
        Gf = Ge + Gn

        def e(G):
            return (G ** 2).mean(axis=0) - (G.mean(axis=0) ** 2 if centred else 0.0)
        out.append(float(wG @ (e(Gf) - e(Ge))))
    return np.array(out)
