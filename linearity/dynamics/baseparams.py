"""Numeric base inertial parameters from the joint-torque regressor (report eq. 2.17–2.19).

The equations of motion are linear in the 10N parameters, ``τ = Y(q, q̇, q̈) π``.  Some
columns of ``Y`` are identically zero (the parameter never appears) and others are linear
combinations of the rest (the parameter only acts grouped with others).  Gautier & Khalil
(1990) find the groups symbolically (eq. 2.18 for revolute, 2.19 for prismatic joints); here
they are found numerically, for the robot's actual kinematics, from ``Y`` stacked over random
samples (seeded):

* rank ``r`` by the SVD of the column-normalised stacked regressor (relative tolerance);
* base columns by a greedy rank-revealing pass in the report's order — link 1 to N, and within a
  link ``XX XY XZ YY YZ ZZ MX MY MZ M``: a column is kept when it is independent of the columns
  kept before it.  This reproduces the Gautier–Khalil choice: for a revolute joint j, ``YY_j``
  (after ``XX_j``), ``MZ_j`` and ``M_j`` (after link j−1's parameters) are the ones dropped;
* every dropped column is written in the kept ones, ``Y_d = Σ_k c_kd Y_k``, so that
  ``Y π = Y_B β`` with the base parameters ``β_k = π_k + Σ_d c_kd π_d`` (eq. 2.18 style),
  ``β = K π``.

Gravity counts: parameters that act only through ``G`` (first moments, masses) are identifiable
only with ``g ≠ 0``; the robot's own gravity is used.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._util.errors import UserError
from ..model import params as P
from ..model.regressor import random_regressor, random_states, report_regressor  # noqa: F401  (re-exported)

if TYPE_CHECKING:
    from ..model.robot import Robot

#: Significant digits kept in the cleaned combination coefficients.
SIG_DIGITS = 10
#: Largest relative move accepted when snapping a coefficient to SIG_DIGITS digits.
SNAP_RTOL = 1e-11
#: Relative size below which a coefficient's contribution is dropped.
DROP_RTOL = 1e-10


@dataclass
class BaseParameters:
    """A base-parameter set of a robot.

    Attributes
    ----------
    n_full: number of parameters 10N.
    rank: number of base parameters r.
    names: base-parameter names, report style: the kept parameter's name (``ZZ2``) when nothing
        is grouped into it, else with an ``R`` (``XXR2``, as ``XXR_{j−1}`` in eq. 2.18).
    base: the kept parameters' names (``XX2``), in order.
    combinations: base name → {parameter: coefficient}, the kept parameter with coefficient 1
        first; coefficients carry units (m, m²) as in eq. 2.18.
    absent: parameters whose regressor column is zero (they never appear).
    dependent: parameters that only appear inside a combination.
    K: (r, 10N) matrix with ``β = K π``.
    base_index, dependent_index, absent_index: 0-based column indices into ``π``.
    check_error: max relative error of ``Y_B K π`` against ``Y π`` on fresh samples.
    """

    n_full: int
    rank: int
    names: list[str]
    base: list[str]
    combinations: dict[str, dict[str, float]]
    absent: list[str]
    dependent: list[str]
    K: np.ndarray
    base_index: np.ndarray
    dependent_index: np.ndarray
    absent_index: np.ndarray
    param_names: list[str]
    check_error: float = float("nan")
    singular_values: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def beta(self, pi: np.ndarray) -> np.ndarray:
        """Base-parameter values ``β = K π`` (``pi``: 10N report order)."""
        return self.K @ np.asarray(pi, dtype=float)

    def text(self, name_width: int | None = None) -> list[str]:
        """Lines ``XXR1 = XX1 + YY2 + 0.1 MZ2 …`` (eq. 2.18 style)."""
        w = name_width or max((len(n) for n in self.names), default=0)
        return [f"{n.ljust(w)} = {format_combination(self.combinations[n])}" for n in self.names]

    def __repr__(self) -> str:
        return f"BaseParameters(rank={self.rank} of {self.n_full})"

    def __str__(self) -> str:
        return f"{self.rank} base parameters of {self.n_full}:\n" + "\n".join(self.text())

    def to_dict(self) -> dict:
        return {"n_params": self.n_full, "rank": self.rank,
                "base": [{"name": n, "combination": dict(self.combinations[n])} for n in self.names],
                "absent": list(self.absent), "dependent": list(self.dependent),
                "check_error": self.check_error}


def format_combination(comb: dict[str, float], digits: int = 10) -> str:
    """``{XX1: 1, YY2: 1, MZ2: 0.3}`` → ``XX1 + YY2 + 0.3 MZ2``."""
    out = ""
    for i, (p, c) in enumerate(comb.items()):
        sign = "-" if c < 0 else "+"
        mag = f"{abs(c):.{digits}g}"
        term = p if mag == "1" else f"{mag} {p}"
        if i == 0:
            out = ("-" if c < 0 else "") + term
        else:
            out += f" {sign} {term}"
    return out


# ---------------------------------------------------------------------- base parameters
def _clean(c: float) -> float:
    """Snap ``c`` to ``SIG_DIGITS`` significant digits when that moves it by less than
    ``SNAP_RTOL`` (least-squares noise: 0.18645124000000002 → 0.18645124, 0.999999999999 → 1);
    otherwise keep it unrounded, so that ``K`` stays exact for non-decimal geometry."""
    r = float(f"{c:.{SIG_DIGITS}g}")
    return r if abs(r - c) <= SNAP_RTOL * abs(c) else float(c)


def base_parameters(robot: Robot, n_samples: int | None = None, seed: int = 0, rtol: float = 1e-9,
                    check_samples: int = 20) -> BaseParameters:
    """The numeric base-parameter set of ``robot`` (module docstring).

    ``n_samples``: random states (default 40, i.e. 4 equations per parameter); ``seed``: their seed;
    ``rtol``: relative tolerance for rank decisions on the column-normalised regressor."""
    n = robot.n
    n_full = P.N_PARAMS * n
    names = P.param_names(n)
    if n_samples is None:
        n_samples = 4 * P.N_PARAMS
    if n_samples * n < n_full:
        raise UserError(f"{n_samples} samples give {n_samples * n} equations for {n_full} parameters; "
                        f"use at least {int(np.ceil(n_full / n))}")
    W = random_regressor(robot, n_samples, seed)
    norms = np.linalg.norm(W, axis=0)
    scale = float(norms.max()) if norms.size else 0.0
    if scale == 0.0:
        raise UserError(f"{robot.name}: the regressor is zero everywhere; nothing is identifiable")
    absent_mask = norms <= rtol * scale
    cols = np.flatnonzero(~absent_mask)
    Wn = W[:, cols] / norms[cols]
    sv = np.linalg.svd(Wn, compute_uv=False)
    rank = int(np.sum(sv > rtol * sv[0]))
    # Greedy threshold in the middle (geometrically) of the singular-value gap.
    lo = sv[rank] if rank < sv.size else 1e-3 * sv[rank - 1]
    tau = float(np.sqrt(sv[rank - 1] * max(lo, 1e-300)) / sv[0])

    kept, dependent = _greedy_columns(W, norms, cols, tau)
    if len(kept) != rank:
        raise UserError(f"{robot.name}: the regressor has no clear rank gap (greedy selection kept "
                        f"{len(kept)} columns, the SVD rank at rtol={rtol:g} is {rank}; relative "
                        f"singular values around the gap: "
                        + ", ".join(f"{v / sv[0]:.2g}" for v in sv[max(rank - 2, 0):rank + 2])
                        + "); try another --rtol")
    kept_a = np.array(kept, dtype=int)
    dep_a = np.array(dependent, dtype=int)
    if dep_a.size:
        # W_D = W_B C, solved on unit columns (better conditioned), then scaled back
        Cn, *_ = np.linalg.lstsq(W[:, kept_a] / norms[kept_a], W[:, dep_a] / norms[dep_a], rcond=None)
        C = Cn * norms[dep_a][None, :] / norms[kept_a][:, None]
    else:
        C = np.zeros((len(kept), 0))
    # Clean: a coefficient whose contribution |c|·|Y_k| is negligible next to |Y_d| is dropped.
    for di, d in enumerate(dep_a):
        for ki, k in enumerate(kept_a):
            c = C[ki, di]
            if abs(c) * norms[k] < DROP_RTOL * norms[d]:
                C[ki, di] = 0.0
            else:
                C[ki, di] = _clean(c)
    K = np.zeros((rank, n_full))
    K[np.arange(rank), kept_a] = 1.0
    if dep_a.size:
        K[:, dep_a] = C
    base_names, combos = _combinations(names, kept_a, dep_a, C)
    bp = BaseParameters(
        n_full=n_full, rank=rank, names=base_names, base=[names[k] for k in kept_a],
        combinations=combos, absent=[names[k] for k in np.flatnonzero(absent_mask)],
        dependent=[names[d] for d in dep_a], K=K, base_index=kept_a, dependent_index=dep_a,
        absent_index=np.flatnonzero(absent_mask), param_names=names, singular_values=sv)
    bp.check_error = verify(robot, bp, n_samples=check_samples, seed=seed + 1)
    return bp


def _greedy_columns(W: np.ndarray, norms: np.ndarray, cols, tau: float) -> tuple[list[int], list[int]]:
    """Greedy pass in the report's order with a growing orthonormal basis (two-pass
    Gram-Schmidt): ``(kept, dependent)`` column indices; a column is kept when its unit
    residual exceeds ``tau``."""
    Q = np.zeros((W.shape[0], 0))
    kept: list[int] = []
    dependent: list[int] = []
    for c in cols:
        w = W[:, c] / norms[c]
        r = w - Q @ (Q.T @ w)
        r = r - Q @ (Q.T @ r)
        nr = np.linalg.norm(r)
        if nr > tau:
            kept.append(int(c))
            Q = np.column_stack([Q, r / nr])
        else:
            dependent.append(int(c))
    return kept, dependent


def _combinations(names: list[str], kept_a: np.ndarray, dep_a: np.ndarray, C: np.ndarray
                  ) -> tuple[list[str], dict[str, dict[str, float]]]:
    """Base parameter names (``XXR1`` for a group, the parameter's own name when alone) and
    each one's combination ``{name: coefficient}``."""
    base_names, combos = [], {}
    for ki, k in enumerate(kept_a):
        comb = {names[k]: 1.0}
        for di, d in enumerate(dep_a):
            if C[ki, di] != 0.0:
                comb[names[d]] = float(C[ki, di])
        p = P.PARAM_NAMES[k % P.N_PARAMS]
        link = k // P.N_PARAMS + 1
        bname = names[k] if len(comb) == 1 else f"{p}R{link}"
        base_names.append(bname)
        combos[bname] = comb
    return base_names, combos


def verify(robot: Robot, bp: BaseParameters, n_samples: int = 20, seed: int = 1,
           pis: list[np.ndarray] | None = None) -> float:
    """Max relative error of ``Y_B (K π)`` against ``Y π`` over fresh random states, for the
    robot's ``π`` and two random ``π``; relative to ``max |Y π|`` of each case."""
    rng = np.random.default_rng(seed)
    W = random_regressor(robot, n_samples, seed)
    if pis is None:
        pis = [robot.pi, rng.normal(size=bp.n_full), rng.uniform(0.1, 2.0, bp.n_full)]
    worst = 0.0
    for pi in pis:
        full = W @ pi
        base = W[:, bp.base_index] @ bp.beta(pi)
        worst = max(worst, float(np.abs(full - base).max() / max(np.abs(full).max(), 1e-300)))
    return worst
