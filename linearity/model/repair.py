"""Export-safe inertias: replace a physically inconsistent link by the nearest consistent one
**with the same dynamics** (the same H, C and G at every q, q̇).

Some published links cannot belong to a real body (ODTÜ-ASELSAN link 1 breaks the triangle
inequality ``I1 + I2 ≥ I3``), yet only a few combinations of their 10 parameters enter the
equations of motion — for a first link turning about the vertical axis only ``ZZ1`` does.
Simulators that check consistency (MuJoCo: "inertia must satisfy A + B >= C") refuse such a
link; an equivalent consistent one usually exists.

Method, per inconsistent link ``j`` (report order π_j, about ``O_j``, in ``B_j``):

1. the joint-torque regressor ``Y`` (:func:`linearity.model.regressor.random_regressor`, random
   states, the robot's gravity) restricted to link j's 10 columns gives the directions
   ``δ`` with ``Y_j δ = 0`` at every state — the changes of π_j that no torque can see
   (the regressor null space of the link, from the SVD of the column-normalised block);
2. ``π_j' = π_j + N z`` (``N`` an orthonormal null basis) with the smallest weighted change
   ``Σ_k (δ_k / s_k)²`` (``s``: the link's inertia, first-moment and mass scales) subject to
   ``J(π_j') − m' t²·diag(1,1,1,0) ⪰ 0`` — the pseudo-inertia LMI with the design's thickness
   margin ``t`` (default 1 mm: the link is at least that thick about its CoM, which keeps the
   CoM inertia positive definite and the triangle inequalities strict).  This is convex; it
   is solved with IPOPT through a Cholesky factor (the design's formulation,
   :mod:`linearity.model.validity`) and the answer is checked afresh;
3. if the null space is empty or no consistent point exists in it, :class:`RepairError`.

Other links are never touched.  H, C, G are unchanged up to rounding (the change lies in the
regressor null space; the tests compare with Pinocchio's CRBA and RNEA).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._util import ipopt
from .._util.errors import UserError
from . import params as P

#: Relative singular-value threshold for the null space of a link's regressor block.
NULL_RTOL = 1e-9
#: Thickness margin t (m) required of a repaired link (as in the design's validity).
DEFAULT_THICKNESS = 1e-3


class RepairError(UserError):
    """No dynamically equivalent consistent link exists (or none was found)."""


@dataclass
class LinkRepair:
    """What changed on one link: report-order parameters before and after (SI)."""

    link: int                 # 1-based
    name: str
    before: np.ndarray
    after: np.ndarray
    problems: list[str]       # the consistency problems it had

    @property
    def changes(self) -> dict[str, tuple[float, float]]:
        """``{parameter name: (before, after)}`` for the entries that moved."""
        out = {}
        for k, nm in enumerate(P.PARAM_NAMES):
            b, a = float(self.before[k]), float(self.after[k])
            if abs(a - b) > 1e-12 * max(1.0, abs(b)):
                out[f"{nm}{self.link}"] = (b, a)
        return out

    def text(self) -> str:
        ch = ", ".join(f"{k} {b:.6g} → {a:.6g}" for k, (b, a) in self.changes.items())
        return f"link {self.link} ({self.name}): {ch or 'no change'}"

    def to_dict(self) -> dict:
        return {"link": self.link, "name": self.name, "problems": list(self.problems),
                "changes": {k: {"before": b, "after": a} for k, (b, a) in self.changes.items()}}


def link_null_space(robot, j: int, n_samples: int = 40, seed: int = 0) -> np.ndarray:
    """Orthonormal basis (10, k) of the changes of link ``j``'s (0-based) parameters that leave
    every joint torque unchanged (the null space of the link's regressor columns)."""
    from .regressor import random_regressor

    W = random_regressor(robot, n_samples, seed)[:, P.N_PARAMS * j:P.N_PARAMS * (j + 1)]
    norms = np.linalg.norm(W, axis=0)
    scale = float(norms.max()) if norms.size else 0.0
    if scale == 0.0:
        return np.eye(P.N_PARAMS)
    d = np.where(norms > NULL_RTOL * scale, norms, 1.0)
    _, sv, Vt = np.linalg.svd(W / d, full_matrices=True)
    rank = int(np.sum(sv > NULL_RTOL * sv[0]))
    Z = Vt[rank:].T / d[:, None]  # null vectors in the original (unscaled) coordinates
    if Z.shape[1] == 0:
        return Z
    Qn, _ = np.linalg.qr(Z)
    return Qn


def _scales(p: np.ndarray) -> np.ndarray:
    m = abs(float(p[9])) or 1.0
    s_i = float(np.max(np.abs(p[:6]))) or 1e-6
    s_h = np.sqrt(s_i * m)
    return np.array([s_i] * 6 + [s_h] * 3 + [m])


def repair_link(p: np.ndarray, N: np.ndarray, thickness: float = DEFAULT_THICKNESS) -> np.ndarray | None:
    """The nearest ``p + N z`` whose pseudo-inertia minus the thickness margin is PSD, or
    None if IPOPT finds none."""
    import casadi as ca

    from . import validity as V

    p = np.asarray(p, dtype=float)
    k = N.shape[1]
    if k == 0:
        return None
    s = _scales(p)
    z = ca.SX.sym("z", k)
    lv = ca.SX.sym("L", 10)
    pn = [float(p[i]) + ca.dot(ca.DM(N[i]), z) for i in range(10)]
    d = [(pn[i] - float(p[i])) / float(s[i]) for i in range(10)]
    f = sum(di * di for di in d)
    # residuals scaled by the inertia scale so that IPOPT's tolerances are relative
    g = ca.vertcat(*V.psd_residuals(pn, [lv[i] for i in range(10)], thickness)) / float(s[0])
    lbx = np.full(k + 10, -np.inf)
    for i in V.DIAG:
        lbx[k + i] = 0.0
    x0 = np.concatenate([np.zeros(k), V.initial_factor(p, thickness)])
    solver = ipopt.nlp_solver("repair", ca.vertcat(z, lv), f, g,
                              {"ipopt.tol": 1e-14, "ipopt.constr_viol_tol": 1e-13, "ipopt.max_iter": 500})
    best = None
    for start in (x0, np.concatenate([np.zeros(k), V.initial_factor(p, thickness) * 1.5])):
        sol, _ = ipopt.run(solver, x0=start, lbx=lbx, ubx=np.full(k + 10, np.inf), lbg=0.0, ubg=0.0)
        zz = np.asarray(sol["x"]).reshape(-1)[:k]
        cand = p + N @ zz
        # the answer must pass on its own: margin LMI (to rounding) and the consistency checks
        ok = V.min_eig_margin(cand, thickness) >= -1e-12 * s[0] and not P.consistency_problems(cand)
        if ok and (best is None or np.sum(((cand - p) / s) ** 2) < np.sum(((best - p) / s) ** 2)):
            best = cand
    return best


def repair_robot(robot, thickness: float = DEFAULT_THICKNESS):
    """``(robot', [LinkRepair])``: ``robot`` with every inconsistent link replaced by the
    nearest consistent one with the same dynamics.  :class:`RepairError` when a link has
    none.  ``robot'.repairs`` lists the changes."""
    pi = robot.pi.reshape(robot.n, P.N_PARAMS).copy()
    repairs: list[LinkRepair] = []
    for j in range(robot.n):
        probs = P.consistency_problems(pi[j])
        if not probs:
            continue
        N = link_null_space(robot, j)
        new = repair_link(pi[j], N, thickness)
        if new is None:
            raise RepairError(
                f"{robot.name}: link {j + 1} ({robot.link_names[j]}) is physically inconsistent "
                f"({probs[0]}) and no consistent link has the same dynamics (the torques see "
                f"{P.N_PARAMS - N.shape[1]} of its 10 parameter combinations); fix its "
                "inertial data by hand")
        repairs.append(LinkRepair(j + 1, robot.link_names[j], pi[j].copy(), new, probs))
        pi[j] = new
    out = robot if not repairs else robot.with_pi(pi.reshape(-1))
    out.repairs = repairs
    return out, repairs
