"""The Linearity Index in torque units: the RMS torque that a constant-coefficient model misses.

Definition (``docs/torque_index.md``).  Over the *motion envelope* — q uniform over the box
R, each q̇_j uniform on [−v_j, v_j], each q̈_j uniform on [−a_j, a_j], all independent — the
linear model ``τ_lin = H* q̈ + C* q̇² + G*`` (``H*`` = the region mean H̄, or its diagonal
with ``h_target="diagonal"``; ``C*`` = 0, or C̄ with ``c_target="constant"``; ``G*`` = Ḡ, or
0 with ``g_target="zero"``) leaves the residual ``e = τ(q, q̇, q̈) − τ_lin`` and

``LE_τ = E‖e‖² = Σ_r E[e_r²]``  (N²·m²; N² for the row of a prismatic joint).

Closed form.  Write ``h_rj = H_rj − H*_rj``, ``c_rk = C_rk − C*_rk`` (k = (i, j), i ≤ j,
``w_k = q̇_i q̇_j``) and ``g_r = G_r − G*_r``, so ``e_r = Σ_j h_rj q̈_j + Σ_k c_rk w_k + g_r``.
The moments of the envelope are ``E q̈_j = 0``, ``E q̈_j q̈_l = δ_jl α_j`` with
``α_j = a_j²/3``; ``E w_k = δ_ij u_i`` with ``u_i = v_i²/3``; and ``E w_k w_m`` is zero
unless the four velocities pair up: ``v_i² v_j²/9`` for k = m = (i, j), i < j;
``v_i⁴/5 = u_i² + κ_i`` with ``κ_i = 4v_i⁴/45`` for k = m = (i, i); ``u_i u_l`` for
k = (i, i), m = (l, l), i ≠ l.  Every product with one q̈ vanishes (odd moment, independence),
as does every product of an off-diagonal column (i < j) with another column.  Hence, exactly,

``E[e_r²] = Σ_j α_j E[h_rj²] + Σ_{i<j} (v_i² v_j²/9) E[c_r,ij²] + Σ_i κ_i E[c_r,ii²]
+ E[(Σ_i u_i c_r,ii + g_r)²]``,

the expectations now over q alone.  The last term is the residual of the *mean-speed static
torque* ``T_r = Σ_i u_i C_r,ii + G_r`` against its target ``Σ_i u_i C*_r,ii + G*_r``: it
holds every surviving cross term (the q̇_a² against the q̇_b² columns, and C q̇² against G).
Each expectation is a box average of a product of two entries, linear in π̃ = [π, 1],
integrated exactly by :func:`linearity.index.le.entry_inner` (the same seam as LE,
:mod:`linearity.index.gram`):
``E[(f − f*)(g − g*)] = π̃ᵀ(Cov(f, g) + d_f d_gᵀ)π̃`` with ``d = ⟨f⟩`` when the target is 0
and ``d = 0`` when it is the mean.  So ``LE_τ(π) = πᵀQ_τπ + 2b_τᵀπ + c_τ`` with Q̃_τ ⪰ 0, no
sampling, no quadrature; springs enter through G as in LE.

Conditions.  Every weight (α, v²v²/9, κ) is positive and T's square is a square, so
LE_τ = 0 exactly when every h, every c and every g vanishes on the box, i.e. when LE = 0 with
``c_target = "zero"`` and the same H and G targets (and the same π̃ null space of Q̃ and Q̃_τ).

Contributions (:meth:`TorqueIndex.contributions`): entry p's share ``E[p · e_r]`` of
``E[e_r²]`` (p = h_rj q̈_j, c_rk w_k or g_r).  The H shares and the off-diagonal C shares are
their own squares (≥ 0); a q̇_i² column and G share the cross terms of T and can be negative.
They add up to LE_τ.  :meth:`TorqueIndex.parts` gives the split by motion instead:
acceleration (H), velocity (C q̇² alone), gravity (G alone) and the velocity-gravity cross.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .._util.errors import UserError
from .._util.inputs import per_joint
from ..dynamics import Dynamics, pairs
from .gram import GramBuilder
from .le import entry_inner, entry_mean
from .quadratic import QuadraticIndex, check_targets, clean_psd


class EnvelopeError(UserError):
    """A motion envelope (joint speeds or accelerations) is missing or not positive."""


# ---------------------------------------------------------------------- the envelope
def velocity_limits(robot) -> np.ndarray:
    """The URDF velocity limits (rad/s or m/s) per joint; NaN where the URDF gives none
    (no ``<limit>``, or velocity 0 or non-finite)."""
    v = np.asarray(robot.model.velocityLimit, dtype=float).reshape(-1)[:robot.n].copy()
    v[~(np.isfinite(v) & (v > 0))] = np.nan
    return v


def _units(robot, what: str) -> list[str]:
    return [("rad" if t == "revolute" else "m") + ("/s" if what == "vmax" else "/s²") for t in robot.joint_types]


def _per_joint(values, robot, what: str, flag: str) -> np.ndarray:
    """One number or one per joint → (N,) array of positive finite numbers (else a one-line
    error naming the joint)."""
    from ..model.robot import parse_number
    n = robot.n
    try:
        if isinstance(values, str):
            parts = [t.strip() for t in values.split(",")]
            if len(parts) == 1:
                arr = np.array([parse_number(parts[0], flag)])
            else:
                arr = np.array([parse_number(t, f"{flag} of joint {k + 1} ({robot.joint_names[k]})" if k < n else flag)
                                for k, t in enumerate(parts)])
        else:
            arr = np.asarray(values, dtype=float).reshape(-1)
    except UserError as e:
        raise EnvelopeError(str(e)) from None
    except (TypeError, ValueError):
        raise EnvelopeError(f"{flag} must be numbers (one, or one per joint), got {values!r}") from None
    return per_joint(arr, n, flag, lower=0.0, strict=True, error=EnvelopeError, names=robot.joint_names,
                     units=_units(robot, what))


def envelope(robot, vmax=None, amax=None, flags: tuple[str, str] = ("vmax", "amax")) -> tuple[np.ndarray, np.ndarray]:
    """The motion envelope ``(v, a)`` (N,) each: ``vmax`` (one number or one per joint; default
    the URDF velocity limits) and ``amax`` (required).  SI units: rad/s, rad/s² for revolute,
    m/s, m/s² for prismatic joints.  ``flags``: how errors name the two inputs."""
    fv, fa = flags
    if vmax is None:
        v = velocity_limits(robot)
        for k, x in enumerate(v):
            if not math.isfinite(x):
                raise EnvelopeError(f"joint {k + 1} ({robot.joint_names[k]}) has no velocity limit in its URDF; "
                                    f"give {fv} (one number or one per joint, {_units(robot, 'vmax')[k]})")
    else:
        v = _per_joint(vmax, robot, "vmax", fv)
    if amax is None:
        raise EnvelopeError(f"the torque index needs {fa}: the largest joint accelerations (one number or one "
                            "per joint; rad/s², m/s² for prismatic joints)")
    a = _per_joint(amax, robot, "amax", fa)
    return v, a


# ---------------------------------------------------------------------- the index
def _sym(M) -> np.ndarray:
    """``(M + Mᵀ)/2``; ``M`` an array (or a ``sum()`` of arrays, typed as possibly the int 0)."""
    return 0.5 * (M + M.T)


class _Sums:
    """The items of the exact pair sweeps, summed per row and per matrix (H, C) and expanded
    once each (the expansion is the (10N+1)² step); centring enters as outer products of means."""

    def __init__(self, gram: GramBuilder, n: int, P: int):
        self.gram, self.P = gram, P
        self.row_items: list[dict] = [{} for _ in range(n)]
        self.row_means: list[list[tuple[float, np.ndarray]]] = [[] for _ in range(n)]
        self.acc_items: dict[str, dict] = {"H": {}, "C": {}}
        self.acc_means: dict[str, list[tuple[float, np.ndarray]]] = {"H": [], "C": []}
        #: (kind, index, weight, items, mean or None): the squared terms of every entry
        self.terms: list = []

    def put(self, kind: str, idx, row: int, w: float, items: dict, mean: np.ndarray | None) -> None:
        from .gram import add_item
        for tgt, M in items.items():
            add_item(self.row_items[row], tgt, w * M)
            add_item(self.acc_items[kind], tgt, w * M)
        if mean is not None:
            self.row_means[row].append((w, mean))
            self.acc_means[kind].append((w, mean))
        self.terms.append((kind, idx, w, items, mean))

    def expand(self, items: dict, means: list[tuple[float, np.ndarray]]) -> np.ndarray:
        from .gram import symmetrise
        M = symmetrise(self.gram.expand(items)) if items else np.zeros((self.P + 1, self.P + 1))
        for w, m in means:
            M -= w * np.outer(m, m)
        return M


class TorqueIndex(QuadraticIndex):
    """``LE_τ(π) = E‖τ − τ_lin‖² = πᵀQ_τπ + 2b_τᵀπ + c_τ`` over the motion envelope, exactly
    (see the module docstring).  N²·m² (N² for prismatic rows).

    Parameters: ``robot``; ``vmax`` (default: the URDF velocity limits) and ``amax``
    (required): one number or one per joint, SI; ``region`` ((N,2) lo/hi, default the joint
    limits); the three targets as in :class:`~linearity.index.le.LinearityIndex`; ``gravity``
    (base frame, m/s², default the robot's); ``dynamics`` (to reuse) or ``engine``.
    The same API as :class:`~linearity.index.le.LinearityIndex` (the core
    :class:`~linearity.index.quadratic.QuadraticIndex`): ``Q``, ``b``, ``c``, :meth:`value`,
    :meth:`gradient`, :meth:`expression`, :meth:`function`, :meth:`contributions`,
    :meth:`to_dict`; and :meth:`rms`, :meth:`row_values`, :meth:`parts`.
    """

    text_renderer = "linearity.present.text:torque_index_text"

    measure = "torque"
    name = "LE_tau"
    what = "the exact torque index"

    def __init__(self, robot, vmax=None, amax=None, region=None, h_target: str = "constant",
                 c_target: str = "zero", g_target: str = "constant", gravity: Sequence[float] | None = None,
                 dynamics: Dynamics | None = None, engine: str = "auto", progress=None,
                 max_memory: float | None = None):
        check_targets(h_target, c_target, g_target)
        self.vmax, self.amax = envelope(robot, vmax, amax)
        self.vmax_source = "URDF velocity limits" if vmax is None else "given"
        self._setup(robot, region, h_target, c_target, g_target, gravity, dynamics, engine, progress,
                    max_memory)
        self._build()

    # ------------------------------------------------------------------ construction
    def _build(self) -> None:
        self._check_build()
        co = self.dynamics.coefficients
        R = GramBuilder(co, self.region)
        self._R = R
        n, P = self.n, self.P
        v2, a2 = self.vmax ** 2, self.amax ** 2
        self.moments = {"E_qdd2": a2 / 3.0, "E_qd2": v2 / 3.0, "E_qd4": v2 ** 2 / 5.0}
        sums = _Sums(R, n, P)
        self.means: dict[tuple[str, tuple[int, ...]], np.ndarray] = {}
        self._rowdata: list[dict] = []
        self._put_h(co, sums)
        M_Ts = []
        for r in range(n):
            if self._progress:
                self._progress(r, n)
            M_Ts.append(self._put_row(co, sums, r))
        rows = np.array([sums.expand(sums.row_items[r], sums.row_means[r]) + M_Ts[r] for r in range(n)])
        self._rows = np.array([_sym(M) for M in rows])
        self._acc = (_sym(sums.expand(sums.acc_items["H"], sums.acc_means["H"])),
                     _sym(sums.expand(sums.acc_items["C"], sums.acc_means["C"])))
        self._terms = sums.terms
        self._parts: dict[str, np.ndarray] | None = None
        self._set_form(clean_psd(_sym(rows.sum(axis=0))))

    def _put_h(self, co, sums: _Sums) -> None:
        """E[h_rj²] weighted by α_j, for row r; the entry (i, j) serves rows i and j."""
        R, alpha = self._R, self.moments["E_qdd2"]
        for i in range(self.n):
            for j in range(i, self.n):
                e = co.h_entry(i, j)
                items, m = R.entry_items(e), entry_mean(e, R)
                cen = m if (self.h_target == "constant" or i == j) else None
                self.means[("H", (i, j))] = self.means[("H", (j, i))] = m
                sums.put("H", (i, j), i, float(alpha[j]), items, cen)
                if i != j:
                    sums.put("H", (j, i), j, float(alpha[i]), items, cen)

    def _put_row(self, co, sums: _Sums, r: int) -> np.ndarray:
        """Row r's C entries and G: their squared terms, and ``M_T`` of the mean-speed static
        torque ``T_r = Σ_i u_i C_r,ii + G_r`` (which holds every surviving cross term)."""
        R, P = self._R, self.P
        v2, u = self.vmax ** 2, self.moments["E_qd2"]
        kappa = 4.0 * v2 ** 2 / 45.0
        c_cen, g_cen = self.c_target == "constant", self.g_target == "constant"
        S: list = []
        diag: dict[int, tuple[list, np.ndarray]] = {}
        d_S = np.zeros(P + 1)
        for k, (i, j) in enumerate(pairs(self.n)):
            e = co.c_entry(r, i, j)
            items, m = R.entry_items(e), entry_mean(e, R)
            self.means[("C", (r, k))] = m
            w = float(v2[i] * v2[j] / 9.0) if i != j else float(kappa[i])
            sums.put("C", (r, k), r, w, items, m if c_cen else None)
            if i == j:
                S.extend(t.scaled(float(u[i])) for t in e)
                d_c = np.zeros(P + 1) if c_cen else m
                diag[k] = (e, d_c)
                d_S += u[i] * d_c
        g = co.g_entry(r, self.gravity)
        m_g = entry_mean(g, R)
        self.means[("G", (r,))] = m_g
        d_g = np.zeros(P + 1) if g_cen else m_g
        T: list = S + list(g)
        d_T = d_S + d_g
        M_T = entry_inner(T, T, R, True) + np.outer(d_T, d_T)
        self._rowdata.append({"diag": diag, "S": S, "d_S": d_S, "g": g, "d_g": d_g, "T": T, "d_T": d_T,
                              "M_T": M_T})
        return M_T

    def _cov_at(self, a: list, b: list, p: np.ndarray) -> float:
        """``⟨f g⟩ − ⟨f⟩⟨g⟩`` of two entries at one π̃ (no expansion to a matrix)."""
        gb = self._R
        return gb.kernels(p).value(gb.cross_items(a, b)) - float(gb.mean(a) @ p) * float(gb.mean(b) @ p)

    # ------------------------------------------------------------------ evaluation
    def row_values(self, pi=None) -> np.ndarray:
        """``E[e_r²]`` per joint r (N), N²·m² (N² for a prismatic joint)."""
        p = self._pit(pi)
        return np.maximum(np.einsum("i,rij,j->r", p, self._rows, p), 0.0)

    def rms(self, pi=None) -> np.ndarray:
        """Per-joint RMS torque the linear model misses, ``√E[e_r²]`` (N·m, or N)."""
        return np.sqrt(self.row_values(pi))

    def rms_total(self, pi=None) -> float:
        """``√(LE_τ / N)``."""
        return math.sqrt(self.value(pi) / self.n)

    def parts(self, pi=None) -> dict[str, float]:
        """LE_τ split by motion: ``H`` (acceleration, Σ α_j E h²), ``C`` (velocity,
        E[(c·q̇²)²]), ``G`` (static, E[g²]) and ``CG`` (2E[(c·q̇²) g], may be negative); they
        add up to :meth:`value`.  H and C do not depend on gravity, G scales with |g|², CG
        with |g|."""
        if self._parts is None:             # built on first use: S_r and G_r Grams per row
            R = self._R
            acc_H, acc_C = self._acc
            M_S = sum(entry_inner(rd["S"], rd["S"], R, True) + np.outer(rd["d_S"], rd["d_S"]) for rd in self._rowdata)
            M_G = sum(entry_inner(rd["g"], rd["g"], R, True) + np.outer(rd["d_g"], rd["d_g"]) for rd in self._rowdata)
            M_T = sum(rd["M_T"] for rd in self._rowdata)
            self._parts = {"H": acc_H, "C": _sym(acc_C + M_S), "G": _sym(M_G), "CG": _sym(M_T - M_S - M_G)}
        p = self._pit(pi)
        return {k: float(p @ M @ p) for k, M in self._parts.items()}

    def contributions(self, pi=None) -> dict[str, np.ndarray]:
        """Each entry's share ``E[p·e_r]`` of ``E[e_r²]``: ``{"H": N×N, "C": N×N(N+1)/2,
        "G": N}`` (N²·m²).  They add up to :meth:`value`; H and the off-diagonal C columns are
        ≥ 0, the q̇_i² columns and G share their cross terms and may be negative."""
        p = self._pit(pi)
        n = self.n
        out = {"H": np.zeros((n, n)), "C": np.zeros((n, n * (n + 1) // 2)), "G": np.zeros(n)}
        kern = self._R.kernels(p)
        for kind, idx, w, items, mean in self._terms:
            v = kern.value(items) - (float(mean @ p) ** 2 if mean is not None else 0.0)
            out[kind][idx] = w * max(v, 0.0)
        # the cross terms: E[c_r,ii (T_r − T*_r)] and E[g_r (T_r − T*_r)] at this π
        u = self.moments["E_qd2"]
        pr = pairs(n)
        for r, rd in enumerate(self._rowdata):
            T = rd["T"]
            dT = float(rd["d_T"] @ p)
            for k, (e, d_c) in rd["diag"].items():
                cov = self._cov_at(e, T, p)
                out["C"][r, k] += u[pr[k][0]] * (cov + float(d_c @ p) * dT)
            out["G"][r] = self._cov_at(rd["g"], T, p) + float(rd["d_g"] @ p) * dT
        return out

    def to_dict(self, pi=None) -> dict:
        """JSON-ready: LE_tau, rms_tau (per joint), rms_tau_total, envelope, contributions,
        totals, parts, region, options."""
        common = self._common_dict(self.contributions(pi))
        units = ["N·m" if t == "revolute" else "N" for t in self.robot.joint_types]
        return {
            "model": common.pop("model"),
            "measure": "torque",
            "LE_tau": self.value(pi),
            "rms_tau": self.rms(pi).tolist(),
            "rms_tau_total": self.rms_total(pi),
            "units": {"LE_tau": "N²·m² (N² for prismatic rows)", "rms_tau": units},
            "envelope": {"vmax": self.vmax.tolist(), "amax": self.amax.tolist(),
                         "vmax_units": _units(self.robot, "vmax"), "amax_units": _units(self.robot, "amax"),
                         "vmax_source": self.vmax_source,
                         "distribution": "q uniform on the region; q̇_j, q̈_j uniform on [−vmax_j, vmax_j], "
                                         "[−amax_j, amax_j]; independent"},
            "parts": self.parts(pi),
            "joints": list(self.robot.joint_names),
            **common,
        }


def before_after(index: TorqueIndex, pi_before, pi_after) -> dict:
    """Report fields of a design that minimised LE_τ: LE_τ, per-joint and total RMS before and
    after, the envelope, and the report's LE (unit weights, the same region, targets and
    gravity) before and after — so that both measures are on record."""
    from .le import LinearityIndex
    le = LinearityIndex(index.robot, region=index.region, h_target=index.h_target, c_target=index.c_target,
                        g_target=index.g_target, gravity=index.gravity.tolist(), dynamics=index.dynamics)
    return {"measure": "torque", "objective": "LE_tau",
            "LE_tau_before": index.value(pi_before), "LE_tau_after": index.value(pi_after),
            "rms_tau_before": index.rms(pi_before).tolist(), "rms_tau_after": index.rms(pi_after).tolist(),
            "rms_tau_total_before": index.rms_total(pi_before), "rms_tau_total_after": index.rms_total(pi_after),
            "envelope": {"vmax": index.vmax.tolist(), "amax": index.amax.tolist(),
                         "vmax_source": index.vmax_source},
            "LE_before": le.value(pi_before), "LE_after": le.value(pi_after)}


__all__ = ["EnvelopeError", "TorqueIndex", "before_after", "envelope", "velocity_limits"]
