"""Spring energy in LD form (report eq. 2.12–2.15) for the LD derivation.

A spring joins ``A`` on link j−1 (coordinates ``a`` in ``B_{j−1}``) to ``D`` on link j
(``d`` in ``B_j``).  In ``B_{j−1}``: ``D = t_j + [M_j] d`` with ``[M_j] = [α_hj][θ_j]`` (single-index
LD terms) and ``t_j = (a_hj, −s_hj S_jj, c_hj S_jj)`` the origin ``O_j``; so
``l² = |t_j + [M_j] d − a|²`` and ``U_sp = ½ k (l² − 2 l0 l + l0²)`` (``l = √l²`` only when
``l0 ≠ 0``).  Points are given as :class:`linearity.springs.Spring` does — in the robot's
joint frames (the base frame for j = 1) — and are moved into the DH frames here.
"""
from __future__ import annotations

import numpy as np
import symengine as se

from .chain import SymChain, num
from .dh import DHTable
from .terms import matmul, rot_alpha, rot_theta


def _to_dh(table: DHTable, link: int, p) -> np.ndarray:
    """A point of link ``link`` (0 = base) from its Pinocchio joint frame into ``B_link``."""
    p = np.asarray(p, dtype=float)
    if link == 0:
        return table.base_R.T @ (p - table.base_p)
    R, t = table.link_from_joint[link - 1] if table.link_from_joint else (np.eye(3), np.zeros(3))
    return R @ p + t


def spring_length_squared(chain: SymChain, j: int, a_prev, d) -> se.Basic:
    """``l²`` of a spring from ``a_prev`` (in ``B_{j−1}``) to ``d`` (in ``B_j``)."""
    M = matmul(rot_alpha(chain.ca[j], chain.sa[j]), rot_theta(chain.ct[j], chain.st[j]))
    t = [chain.a[j], -chain.sa[j] * chain.S[j], chain.ca[j] * chain.S[j]]
    dd = [num(x) if not isinstance(x, se.Basic) else x for x in d]
    aa = [num(x) if not isinstance(x, se.Basic) else x for x in a_prev]
    v = [t[r] + sum((M[r][c] * dd[c] for c in range(3)), se.Integer(0)) - aa[r] for r in range(3)]
    return se.expand(sum((x * x for x in v), se.Integer(0)))


def spring_energy(chain: SymChain, table: DHTable, springs) -> se.Basic:
    """Σ ``½ k (l − l0)²`` over ``springs`` (eq. 2.12), in the chain's symbols."""
    U = se.Integer(0)
    for s in springs:
        j = int(s.link)
        if not 1 <= j <= chain.n:
            from ..springs import SpringError
            raise SpringError(f"spring on link {j}: the robot has links 1…{chain.n}")
        l2 = spring_length_squared(chain, j, _to_dh(table, j - 1, s.point_prev), _to_dh(table, j, s.point))
        k = num(s.stiffness)
        l0 = float(s.free_length)
        if l0 == 0.0:
            U += k * l2 / 2
        else:
            U += k * (l2 - 2 * num(l0) * se.sqrt(l2) + num(l0 * l0)) / 2
    return se.expand(U)
