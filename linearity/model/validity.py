"""Physical validity of every link of a design, as smooth constraints for IPOPT.

Parametrisation (chosen for this project)
-----------------------------------------
The design keeps the report's link parameters π_j as the optimisation variables (so that
LE stays the quadratic πᵀQπ + 2bᵀπ + c of the variables when nothing else is free) and
imposes physical consistency through the pseudo-inertia (Wensing, Kim & Slotine 2017)

    J(π_j) = [[½tr(I_O)·1 − I_O, h], [hᵀ, m]]  ⪰  0,

which holds exactly when some non-negative mass distribution has these parameters.
IPOPT needs smooth constraints, so the LMI is written with an auxiliary lower-triangular factor:

    J(π_j) − m·t²·diag(1, 1, 1, 0) = L Lᵀ,   L lower-triangular   (10 equations),

with the diagonal of L written as ``L_kk = exp(θ_k)`` (log-Cholesky, Rucker & Wensing 2022).
The margin ``t`` (default 1 mm) asks the link to have an r.m.s. thickness of at least ``t``
about its centre of mass in every direction; it keeps the inertia about the centre of mass
strictly positive definite (no rods or point links, which Pinocchio's and
:mod:`linearity.model.params`' checks would flag) while being negligible next to real link inertias.

Why this choice:

* π stays the variable, so LE stays the quadratic πᵀQπ + 2bᵀπ + c of the variables and the
  mass, centre-of-mass (``MX − lo·M ≥ 0``) and inertia bounds stay *linear*; π is affine in
  the variables when no position is free, so the problem is convex in π.
* With ``L_kk = exp(θ_k)`` the map θ ↦ L Lᵀ is a diffeomorphism onto the open PD cone, so the
  lifted problem has no spurious stationary points: a KKT point of it is a KKT point of the
  convex problem ``min LE s.t. J ⪰ margin``.  (The plain Cholesky lifting with ``L_kk ≥ 0``
  has saddle points where a column of L vanishes — on the planar 3R design IPOPT stopped at
  such a point (LE ≈ 31 instead of 0, certificate failed) or ended in a failed restoration.)
* The open cone cannot hold a solution that lies *on* the boundary (a link exactly at its
  thickness margin); such solutions are polished from the log-Cholesky answer with
  ``L_kk ≥ 0`` bounds (warm start near the optimum), and the multipliers of the 10 equations
  then form a 4×4 matrix Z; ``Z ⪰ 0`` (with ``Z·J = 0``) certifies the KKT conditions of the
  convex problem, i.e. global optimality, whenever π is affine in the variables
  (:func:`dual_certificate`).

A design at which the equations hold is physically consistent by construction.

Bolt-on bodies of positive mass are consistent by construction, and a sum of consistent
bodies is consistent, so a link that only receives bodies needs no constraint when its own
published parameters are consistent.
"""
from __future__ import annotations

import numpy as np

from .params import pseudo_inertia_entries

#: Index pairs (row, col) of the upper triangle of a 4×4 matrix, in constraint order.
TRI = [(a, b) for a in range(4) for b in range(a, 4)]
#: Default thickness margin t (m).
DEFAULT_THICKNESS = 1e-3


def pseudo_inertia_expr(p: list):
    """4×4 nested list J(π_j) for a report-order list ``p`` (floats or CasADi symbols)."""
    return pseudo_inertia_entries(p)


def lower_from_vector(v: list):
    """4×4 lower-triangular nested list from 10 entries in row order (L00, L10, L11, …)."""
    L = [[0] * 4 for _ in range(4)]
    k = 0
    for a in range(4):
        for b in range(a + 1):
            L[a][b] = v[k]
            k += 1
    return L


#: Positions of the diagonal entries of L in the 10-vector.
DIAG = [0, 2, 5, 9]


def psd_residuals(p: list, lvec: list, thickness: float) -> list:
    """The 10 equations J(π_j) − m t² diag(1,1,1,0) − L Lᵀ = 0 (upper triangle, :data:`TRI`)."""
    J = pseudo_inertia_expr(p)
    L = lower_from_vector(lvec)
    m = p[9]
    out = []
    for a, b in TRI:
        llt = 0
        for k in range(4):
            if not (isinstance(L[a][k], int) or isinstance(L[b][k], int)):
                llt = llt + L[a][k] * L[b][k]
        margin = m * thickness ** 2 if (a == b and a < 3) else 0
        out.append(J[a][b] - margin - llt)
    return out


def initial_factor(p: np.ndarray, thickness: float) -> np.ndarray:
    """A starting L (10-vector) for link parameters ``p``: the Cholesky factor of the shifted
    pseudo-inertia, regularised if it is not positive definite (an inconsistent start)."""
    J = np.array(pseudo_inertia_expr(list(np.asarray(p, dtype=float))), dtype=float)
    J[:3, :3] -= p[9] * thickness ** 2 * np.eye(3)
    scale = max(float(np.max(np.abs(np.diag(J)))), 1e-12)
    for eps in (0.0, 1e-9, 1e-6, 1e-4, 1e-2, 1e-1, 1.0):
        try:
            L = np.linalg.cholesky(J + eps * scale * np.eye(4))
            break
        except np.linalg.LinAlgError:
            continue
    else:  # pragma: no cover - the last shift is always positive definite
        L = np.eye(4) * np.sqrt(scale)
    return np.array([L[a, b] for a in range(4) for b in range(a + 1)])


def min_eig_margin(p: np.ndarray, thickness: float) -> float:
    """Smallest eigenvalue of J(π_j) − m t² diag(1,1,1,0) (≥ 0 for a valid design link)."""
    J = np.array(pseudo_inertia_expr(list(np.asarray(p, dtype=float))), dtype=float)
    J[:3, :3] -= p[9] * thickness ** 2 * np.eye(3)
    return float(np.linalg.eigvalsh(J)[0])


def min_eig_pseudo(p: np.ndarray) -> float:
    """Smallest eigenvalue of the pseudo-inertia J(π_j) (≥ 0 ⇔ physically consistent)."""
    return float(np.linalg.eigvalsh(np.array(pseudo_inertia_expr(list(np.asarray(p, dtype=float))),
                                             dtype=float))[0])


def dual_certificate(lam: np.ndarray) -> np.ndarray:
    """The 4×4 dual matrix Z of the LMI from IPOPT's multipliers of the 10 equations.

    CasADi's Lagrangian is f + λᵀg with g = vec_upper(J − margin − LLᵀ); writing
    λᵀ vec_upper(J) = ⟨Λ, J⟩ gives Λ_aa = λ_aa, Λ_ab = λ_ab/2, and the convex problem's
    Lagrangian f − ⟨Z, J⟩ gives Z = −Λ.  Z ⪰ 0 certifies the KKT conditions of the convex
    problem."""
    Lam = np.zeros((4, 4))
    for k, (a, b) in enumerate(TRI):
        if a == b:
            Lam[a, a] = lam[k]
        else:
            Lam[a, b] = Lam[b, a] = 0.5 * lam[k]
    return -Lam
