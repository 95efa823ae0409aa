"""Spring energy in LD form (report eq. 2.12–2.15) for the LD derivation.

A spring joins ``A`` on link i (coordinates ``a`` in ``B_i``; i = 0 is the ground) to ``D`` on
a later link j of the chain (``d`` in ``B_j``).  A point ``w`` of ``B_k`` is ``t_k + [M_k] w`` in
``B_{k−1}``, with ``[M_k] = [α_hk][θ_k]`` (single-index LD terms) and ``t_k = (a_hk, −s_hk S_kk,
c_hk S_kk)`` the origin ``O_k``; so ``D = t_{i+1} + [M_{i+1}](t_{i+2} + … + [M_j] d)`` in ``B_i``,
``l² = |D − a|²`` and ``U_sp = ½ k (l² − 2 l0 l + l0²)`` (``l = √l²`` only when
``l0 ≠ 0``).  Points are given as :class:`linearity.model.springs.Spring` does — in the robot's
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


def spring_length_squared(chain: SymChain, j: int, a_prev, d, i: int | None = None) -> se.Basic:
    """``l²`` of a spring from ``a_prev`` (in ``B_i``, default ``i = j − 1``) to ``d`` (in ``B_j``)."""
    i = j - 1 if i is None else i
    w = [num(x) if not isinstance(x, se.Basic) else x for x in d]
    for k in range(j, i, -1):
        M = matmul(rot_alpha(chain.ca[k], chain.sa[k]), rot_theta(chain.ct[k], chain.st[k]))
        t = [chain.a[k], -chain.sa[k] * chain.S[k], chain.ca[k] * chain.S[k]]
        w = [t[r] + sum((M[r][c] * w[c] for c in range(3)), se.Integer(0)) for r in range(3)]
    aa = [num(x) if not isinstance(x, se.Basic) else x for x in a_prev]
    v = [w[r] - aa[r] for r in range(3)]
    return se.expand(sum((x * x for x in v), se.Integer(0)))


def spring_energy(chain: SymChain, table: DHTable, springs) -> se.Basic:
    """Σ ``½ k (l − l0)²`` over ``springs`` (eq. 2.12), in the chain's symbols."""
    U = se.Integer(0)
    for s in springs:
        j = int(s.link)
        i = j - 1 if s.from_link is None else int(s.from_link)
        if not 1 <= j <= chain.n:
            from ...model.springs import SpringError
            raise SpringError(f"{s.label}: the robot has links 1…{chain.n}")
        l2 = spring_length_squared(chain, j, _to_dh(table, i, s.point_prev), _to_dh(table, j, s.point), i)
        if getattr(s, "mount", None) is not None:
            from ...model.springs import SpringError
            raise SpringError(f"{s.label}: the LD engine derives ideal springs only; a real part (mount = "
                              f"{s.mount}) goes slack below its free length: use --engine pinocchio")
        k = num(s.stiffness)
        l0 = float(s.free_length)
        if l0 == 0.0:
            U += k * l2 / 2
        else:
            U += k * (l2 - 2 * num(l0) * se.sqrt(l2) + num(l0 * l0)) / 2
    return se.expand(U)
