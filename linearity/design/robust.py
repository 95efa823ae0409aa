"""Designs that survive a payload and manufacturing tolerances (``[payload]``, ``[tolerance]``,
``adjust`` in ``[[springs]]``; docs/payload.md).

**Payload.**  A point mass ``m`` at ``p`` on link ``j`` enters π linearly, ``π(m) = π + m f``
(:func:`linearity.model.payload.payload_direction`).  With ``LE(z) = zᵀ Q_z z`` over
``z = [π; σ; 1]`` and ``z(m) = z + m f``, for ``m`` uniform on ``[lo, hi]``

    E[LE] = LE(z + E[m] f) + Var(m) · fᵀ Q f,     E[m] = (lo + hi)/2,  Var(m) = (hi − lo)²/12,

still a quadratic form in π and σ, with a constant ``Var(m) fᵀQf`` no design can change.  The
levels are ``levels`` masses evenly spaced from lo to hi (inclusive).  With ``adjust`` on a
spring, that spring's stiffness or one attachment point has a separate value per level, and
the objective is the mean LE over the levels, each at its own values.

**Tolerances.**  Each designed spring's stiffness is ``k(1 + e)`` and its attachment points
``a + δa``, ``d + δd``, with ``e ~ U[−w_k, w_k]`` and every coordinate of ``δa``, ``δd`` ~
``U[−w_p, w_p]``, all independent (``E e = 0``, ``E e² = w²/3``).  The features
``σ = k(1 + e) u``, ``u = (1, a', d', a' ⊗ d')``, have ``E σ = σ̄`` (the nominal features), so

    E[LE] = LE(z̄) + Σ_s tr(Q_ss Cov σ_s),   Cov σ_s = k²[s_k² ū ūᵀ + (1 + s_k²) Cov u],

``s_k² = w_k²/3`` and ``Cov u`` (:func:`feature_covariance`) polynomial in ``a``, ``d`` with
``v = w_p²/3``: ``Cov(a'_m, a'_m) = v``, ``Cov(a'_m, a'_m d'_n) = v d_n``, ``Cov(a'_m d'_n,
a'_m' d'_n') = v δ_mm' d_n d_n' + v δ_nn' a_m a_m' + v² δ_mm' δ_nn'`` (likewise for ``d``).
Springs are independent of each other, so only the diagonal blocks ``Q_ss`` enter.  The
spring masses stay at their nominal points (the tolerances act on the spring force).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .fields import _check_keys, _err, _interval, _link_ref, _num, _vec3

if TYPE_CHECKING:
    from ..model.payload import Payload

#: what ``adjust`` may re-set per payload level
ADJUST = ("from", "to", "stiffness")


@dataclass
class PayloadSpec:
    """``[payload]``: ``mass`` (lo, hi) kg, ``link`` (reference or None = last link),
    ``point`` (m, in ``B_link``), ``levels`` (masses evenly spaced lo…hi, inclusive)."""

    mass: tuple[float, float]
    link: int | str | None = None
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    levels: int = 6

    @property
    def masses(self) -> list[float]:
        lo, hi = self.mass
        return [float(m) for m in np.linspace(lo, hi, self.levels)] if self.levels > 1 else [lo]

    @property
    def mean(self) -> float:
        return 0.5 * (self.mass[0] + self.mass[1])

    @property
    def variance(self) -> float:
        return (self.mass[1] - self.mass[0]) ** 2 / 12.0

    def resolve(self, robot) -> list[Payload]:
        """The payload at each level as a :class:`~linearity.model.payload.Payload` (its moving
        link and the point in that link's frame, checked on ``robot``)."""
        from ..model.payload import Payload, resolve_payload_link
        j, p = resolve_payload_link(robot, self.link, self.point, "payload.link")
        return [Payload(m, j, p) for m in self.masses]


@dataclass
class ToleranceSpec:
    """``[tolerance]``: relative stiffness error ``stiffness``, absolute attachment-point error
    ``point`` (m, per coordinate), both half-widths of uniform errors; ``robust``: minimise the
    expected LE under them instead of the nominal LE."""

    stiffness: float = 0.0
    point: float = 0.0
    robust: bool = False
    extra: dict[str, Any] = field(default_factory=dict)


# ---------------------------------------------------------------------------- parsing
def parse_payload_table(data: dict, spec, src: str) -> None:
    """``[payload]`` → ``spec.payload`` (checked; the link is resolved on the robot later)."""
    if "payload" not in data:
        return
    t = data["payload"]
    _check_keys(t, ("mass", "link", "point", "levels"), src, "payload")
    if spec.measure != "le":
        raise _err(src, "payload", 'a payload design needs measure = "le" (the torque index is not supported yet)')
    if "mass" not in t:
        raise _err(src, "payload.mass", "missing: a mass (kg) or a range [lo, hi]")
    lo, hi = _interval(t["mass"], src, "payload.mass", nonneg=True)
    ps = PayloadSpec(mass=(lo, hi))
    if "link" in t:
        ps.link = _link_ref(t["link"], src, "payload.link")
    if "point" in t:
        ps.point = _vec3(t["point"], src, "payload.point")
    if "levels" in t:
        v = t["levels"]
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 100:
            raise _err(src, "payload.levels", f"expected a whole number of levels from 1 to 100, got {v!r}")
        ps.levels = v
    elif hi == lo:
        ps.levels = 1
    if hi == lo and ps.levels > 1:
        raise _err(src, "payload.levels", f"the mass is fixed at {lo:g} kg: several levels would all be the "
                   "same; give a range mass = [lo, hi] or drop levels")
    spec.payload = ps


def parse_tolerance_table(data: dict, spec, src: str) -> None:
    """``[tolerance]`` → ``spec.tolerance``."""
    if "tolerance" not in data:
        return
    t = data["tolerance"]
    _check_keys(t, ("stiffness", "point", "robust"), src, "tolerance")
    ts = ToleranceSpec()
    for k, unit in (("stiffness", "relative, 0.05 = ±5 %"), ("point", "m")):
        if k in t:
            v = _num(t[k], src, f"tolerance.{k}")
            if v < 0:
                raise _err(src, f"tolerance.{k}", f"must be ≥ 0 ({unit}), got {v:g}; a tolerance is a "
                           "half-width ±w")
            if k == "stiffness" and v >= 1:
                raise _err(src, "tolerance.stiffness", f"{v:g} would allow a negative stiffness; give a "
                           "relative half-width below 1 (0.05 = ±5 %)")
            setattr(ts, k, v)
    if "robust" in t:
        if not isinstance(t["robust"], bool):
            raise _err(src, "tolerance.robust", "expected true or false")
        ts.robust = t["robust"]
    if not spec.springs:
        raise _err(src, "tolerance", "the tolerances apply to designed [[springs]]; this design has none")
    spec.tolerance = ts


def check_adjust(spec, src: str) -> None:
    """``adjust`` in ``[[springs]]``: a free quantity, and a payload with ≥ 2 levels."""
    adjusted = [sp for sp in spec.springs if sp.adjust is not None]
    for sp in adjusted:
        key = f"{sp.key}.adjust"
        if sp.adjust not in ADJUST:
            raise _err(src, key, f"must be one of {', '.join(repr(a) for a in ADJUST)}, got {sp.adjust!r}")
        if sp.adjust == "stiffness" and sp.stiffness[1] <= sp.stiffness[0]:
            raise _err(src, key, f"spring '{sp.name}': the stiffness is fixed at {sp.stiffness[0]:g} N/m, "
                       "nothing to adjust; give stiffness = [lo, hi]")
        if sp.adjust in ("from", "to"):
            kind = (sp.at_from if sp.adjust == "from" else sp.at_to)[0]
            if kind == "at":
                raise _err(src, key, f"spring '{sp.name}': the '{sp.adjust}' point is fixed (at_{sp.adjust}); "
                           f"an adjusted point needs rail_{sp.adjust} or box_{sp.adjust}")
    if adjusted:
        if spec.payload is None:
            raise _err(src, adjusted[0].key + ".adjust", "an adjustment re-balances per payload level: add a "
                       "[payload] table with mass = [lo, hi]")
        if spec.payload.levels < 2:
            raise _err(src, "payload.levels", f"{spec.payload.levels} level with an adjustment: give levels ≥ 2 "
                       "(masses evenly spaced from lo to hi)")


# ---------------------------------------------------------------------------- tolerance maths
def feature_covariance(a, d, v: float) -> dict[tuple[int, int], Any]:
    """Non-zero entries ``{(r, c): value}`` of ``Cov u`` (16 × 16, both triangles) for
    ``u = (1, a', d', a' ⊗ d')`` with ``a' = a + δa``, ``d' = d + δd`` and independent
    zero-mean coordinate errors of variance ``v`` (m²).  ``a``, ``d``: floats or CasADi
    symbols (row-major ``a_m d_n`` at ``7 + 3m + n``, as :func:`linearity.model.springs.feature_vector`)."""
    out: dict[tuple[int, int], Any] = {}
    if v == 0:
        return out

    def put(r: int, c: int, val) -> None:
        out[(r, c)] = out.get((r, c), 0) + val
        if r != c:
            out[(c, r)] = out.get((c, r), 0) + val
    for m in range(3):
        put(1 + m, 1 + m, v)
        put(4 + m, 4 + m, v)
        for n in range(3):
            put(1 + m, 7 + 3 * m + n, v * d[n])
            put(4 + n, 7 + 3 * m + n, v * a[m])
    for m in range(3):
        for n in range(3):
            r = 7 + 3 * m + n
            for m2 in range(3):
                for n2 in range(3):
                    c = 7 + 3 * m2 + n2
                    if c < r:
                        continue
                    val: Any = 0
                    if m == m2:
                        val = val + v * d[n] * d[n2]
                    if n == n2:
                        val = val + v * a[m] * a[m2]
                    if m == m2 and n == n2:
                        val = val + v * v
                    if not (isinstance(val, (int, float)) and val == 0):
                        put(r, c, val)
    return out


def tolerance_term(Qss: np.ndarray, k, a, d, sigma, stiffness: float, point: float):
    """``tr(Q_ss Cov σ)`` for one spring (module docstring): ``Qss`` its 16 × 16 block of the
    index, ``k`` (N/m), ``a``, ``d`` (m), ``sigma`` its nominal features (floats or CasADi)."""
    s2, v = stiffness ** 2 / 3.0, point ** 2 / 3.0
    out: Any = 0
    if s2:
        out = out + s2 * _bilin(Qss, sigma)
    cov = feature_covariance(a, d, v)
    if cov:
        tr: Any = 0
        for (r, c), val in cov.items():
            if Qss[r, c] != 0:
                tr = tr + float(Qss[r, c]) * val
        out = out + (1 + s2) * k * k * tr
    return out


def _bilin(Q: np.ndarray, s):
    import casadi as ca
    if isinstance(s, ca.SX):
        return ca.bilin(ca.DM(Q), s, s)
    s = np.asarray(s, dtype=float)
    return float(s @ Q @ s)


def spring_blocks(index) -> list[np.ndarray]:
    """The diagonal 16 × 16 blocks ``Q_ss`` of the index's form, one per spring group."""
    return [index.Qz[index.layout[("spring", s)], index.layout[("spring", s)]]
            for s in range(len(index.spring_groups))]


def expected_tolerance(index, springs: list, stiffness: float, point: float) -> float:
    """``Σ_s tr(Q_ss Cov σ_s)`` (numbers) for ``springs``: one :class:`linearity.model.springs.Spring`
    per spring group of ``index``, in order."""
    from ..model.springs import feature_vector
    blocks = spring_blocks(index)
    return float(sum(tolerance_term(Q, s.stiffness, s.point_prev, s.point, feature_vector(s), stiffness, point)
                     for Q, s in zip(blocks, springs)))


# ---------------------------------------------------------------------------- the objective
def needs_objective(problem) -> bool:
    """The design minimises something other than the nominal LE (a payload, or ``robust``)."""
    tol = problem.tolerance
    return problem.payload is not None or bool(tol is not None and tol.robust)


def _le_expr(index, pi, sigma):
    import casadi as ca
    if sigma.numel():
        return index.expression(pi, sigma)
    Q = ca.DM(0.5 * (np.asarray(index.Q) + np.asarray(index.Q).T))
    return ca.bilin(Q, pi, pi) + 2 * ca.dot(ca.DM(np.asarray(index.b).reshape(-1)), pi) + float(index.c)


def level_values(problem, level: int) -> list[tuple]:
    """``(k, a, d, σ)`` of every designed spring at payload level ``level`` (0-based), as
    expressions of the design variables."""
    sig = problem.level_sigma[level] if problem.level_sigma else problem.sigma_expr
    out = []
    for s_idx, rec in enumerate(problem.springs):
        k, a, d = rec["levels"][level] if rec["levels"] else (rec["k"], rec["a"], rec["d"])
        out.append((k, a, d, sig[16 * s_idx:16 * s_idx + 16]))
    return out


def _tol_expr(problem, level: int, blocks: list[np.ndarray]):
    tol = problem.tolerance
    return sum((tolerance_term(Q, k, a, d, s, tol.stiffness, tol.point)
                for Q, (k, a, d, s) in zip(blocks, level_values(problem, level))), 0)


def payload_constant(index, f: np.ndarray, variance: float) -> float:
    """``Var(m) · fᵀQf``: the part of the expected LE over the payload no design changes."""
    return float(variance * (f @ np.asarray(index.Q) @ f))


def objective(problem):
    """The CasADi objective of a design with a payload or ``robust = true`` (module docstring):
    without adjustment ``LE(π + E[m] f, σ) + Var(m) fᵀQf``; with adjustment the mean over the
    levels of ``LE(π + m_i f, σ_i)``; ``robust`` adds each level's tolerance term."""
    index, pi, pl = problem.index, problem.pi_expr, problem.payload
    robust = problem.tolerance is not None and problem.tolerance.robust
    blocks = spring_blocks(index) if robust else []
    if pl is None:
        f = _le_expr(index, pi, problem.sigma_expr)
        return f + _tol_expr(problem, 0, blocks) if robust else f
    import casadi as ca
    fdir = ca.DM(pl["direction"])
    if not problem.adjusted:
        f = _le_expr(index, pi + pl["mean"] * fdir, problem.sigma_expr) + payload_constant(
            index, pl["direction"], pl["variance"])
        return f + _tol_expr(problem, 0, blocks) if robust else f
    terms = []
    for lev, m in enumerate(pl["levels"]):
        t = _le_expr(index, pi + m * fdir, problem.level_sigma[lev])
        terms.append(t + _tol_expr(problem, lev, blocks) if robust else t)
    return sum(terms[1:], terms[0]) / len(terms)


# ---------------------------------------------------------------------------- the report
def level_sigma_values(res, level: int) -> np.ndarray:
    """The designed springs' features σ at payload level ``level`` of a solved design."""
    import casadi as ca
    pr = res.problem
    if not pr.level_sigma or not pr.level_sigma[level].numel():
        return np.asarray(res.sigma_after, dtype=float)
    return np.asarray(ca.Function("s", [pr.x], [pr.level_sigma[level]])(res.x), dtype=float).reshape(-1)


def _le(index, pi, sigma) -> float:
    return index.value(pi, sigma) if len(sigma) else index.value(pi)


def payload_report(res) -> dict | None:
    """``report["payload"]`` of a solved design: the mass range, link, point, the exact expected
    LE over a uniform mass before (the original arm) and after, and per level the LE before and
    after and whether a spring is adjusted (file names are added when the files are written)."""
    pr = res.problem
    pl = pr.payload
    if pl is None:
        return None
    index, f = pr.index, pl["direction"]
    const = payload_constant(index, f, pl["variance"])
    before = index.value(res.pi_before + pl["mean"] * f) + const
    levels = []
    for lev, m in enumerate(pl["levels"]):
        sig = level_sigma_values(res, lev)
        levels.append({"mass": m, "LE_before": index.value(res.pi_before + m * f),
                       "LE_after": _le(index, res.pi_after + m * f, sig), "adjusted": pr.adjusted,
                       "springs": None})
    if pr.adjusted:   # no single design carries every level: the expectation of the level-wise design
        after = float(np.mean([lv["LE_after"] for lv in levels]))
        note = ("an adjusted design: LE_expected_after is the mean LE over the levels, each at its own "
                "adjusted springs (the objective)")
    else:
        after = _le(index, res.pi_after + pl["mean"] * f, res.sigma_after) + const
        note = ("exact expectation over a mass uniform on [lo, hi]: LE(π + E[m] φ) + Var(m) φᵀQφ; "
                f"Var(m) φᵀQφ = {const:.10g} is the same for every design")
    for lv in levels:
        lv["reduction_pct"] = 100.0 * (1.0 - lv["LE_after"] / lv["LE_before"]) if lv["LE_before"] > 0 else 0.0
    return {"mass": pl["mass"], "link": pl["link"], "link_name": pl["link_name"], "point": pl["point"],
            "LE_expected_before": before, "LE_expected_after": after,
            "reduction_pct": 100.0 * (1.0 - after / before) if before > 0 else 0.0,
            "variance_term": const, "note": note, "levels": levels}


def tolerance_report(res) -> dict | None:
    """``report["tolerance"]``: the exact expected LE under the tolerances, without payload and
    (with a payload) per level and over the payload range."""
    pr = res.problem
    tol = pr.tolerance
    if tol is None:
        return None
    index = pr.index
    n_levels = len(pr.payload["levels"]) if pr.payload else 1
    terms = [expected_tolerance(index, res.spring_objects(lev if pr.adjusted else 0), tol.stiffness, tol.point)
             for lev in range(n_levels)]
    out = {"stiffness": tol.stiffness, "point": tol.point, "robust": tol.robust,
           "distribution": "uniform and independent: k(1 + e), e ~ U[-w_k, w_k]; every coordinate of both "
                           "attachment points + U[-w_p, w_p] (m); spring masses at their nominal points",
           "LE_nominal": res.le_after, "LE_expected": res.le_after + terms[0], "tolerance_term": terms[0]}
    if pr.payload:
        out["levels"] = [{"mass": m, "tolerance_term": t} for m, t in zip(pr.payload["levels"], terms)]
    return out
