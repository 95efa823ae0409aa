"""Lipkin-Duffy (LD) terms: single- and multi-index, increasing and decreasing, and duals.

Report appendix 1 (docs/method.md §4).  ``[M_ij…n] = [α_hi][θ_i][α_ij][θ_j]…[α_mn][θ_n]`` has the
elements ``[[P U X], [Q V Y], [R W Z]]``: columns are the images of the x, y, z axes of
``B_n`` in ``B_h``; the third column ``(X, Y, Z)_{i…m}`` is the third column of
``[M_{i…m}][α_mn]`` and so carries one more twist (eq. 2.4–2.6).

The functions here work on anything that supports ``+ - *`` (floats, numpy, sympy,
symengine, casadi); their arguments are cosines and sines, never angles, so that a twist
of exactly −π/2 gives exact 0 and −1.

Index lists: ``ct[k], st[k]`` are cos/sin of θ for the joints of the index set in order,
``ca[k], sa[k]`` the cos/sin of the twist *before* each of those joints and
``ca[-1], sa[-1]`` … see each function for the exact alignment.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

LETTERS = (("P", "Q", "R"), ("U", "V", "W"), ("X", "Y", "Z"))


def rot_alpha(c, s):
    """``[α]`` = RotX (eq. 2.7) from cos/sin."""
    return [[1, 0, 0], [0, c, -s], [0, s, c]]


def rot_theta(c, s):
    """``[θ]`` = RotZ (eq. 2.8) from cos/sin."""
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


D_THETA = [[0, -1, 0], [1, 0, 0], [0, 0, 0]]   # eq. 2.24: d[θ]/dθ = [dθ][θ]
D_ALPHA = [[0, 0, 0], [0, 0, -1], [0, 1, 0]]   # d[α]/dα = [dα][α]


def matmul(A, B):
    return [[sum((A[r][k] * B[k][c] for k in range(3)), 0) for c in range(3)] for r in range(3)]


def single_increasing(c_hi, s_hi, c_i, s_i, c_ij, s_ij) -> dict[str, Any]:
    """Single-index terms with increasing indices h < i < j (eq. E.1–E.3)."""
    return {"P": c_i, "Q": c_hi * s_i, "R": s_hi * s_i,
            "U": -s_i, "V": c_hi * c_i, "W": s_hi * c_i,
            "X": s_ij * s_i, "Y": -(s_hi * c_ij + c_hi * s_ij * c_i),
            "Z": c_hi * c_ij - s_hi * s_ij * c_i}


def single_decreasing(c_hi, s_hi, c_i, s_i, c_ij, s_ij) -> dict[str, Any]:
    """Single-index terms with decreasing indices (eq. E.4–E.6): the roles of α_hi, α_ij swap."""
    return {"P": c_i, "Q": c_ij * s_i, "R": s_ij * s_i,
            "U": -s_i, "V": c_ij * c_i, "W": s_ij * c_i,
            "X": s_hi * s_i, "Y": -(s_ij * c_hi + c_ij * s_hi * c_i),
            "Z": c_ij * c_hi - s_ij * s_hi * c_i}


def _step(E, F, G, c_f, s_f, c_ef, s_ef):
    """One recursion step (eq. E.7/E.8): E, E*, F, G of the longer index set."""
    Es = s_f * E + c_f * F
    return c_f * E - s_f * F, Es, c_ef * Es - s_ef * G, s_ef * Es + c_ef * G


def multi_increasing(ca: Sequence, sa: Sequence, ct: Sequence, st: Sequence) -> dict[str, Any]:
    """Terms ``E_{f g … k}`` for the increasing set f…k (n = len(ct) ≥ 1 joints), eq. E.7.

    ``ca[p], sa[p]`` (p = 0…n) are the twists α_ef, α_fg, …, α_kl: ``ca[p]`` precedes joint p
    and ``ca[n]`` (= α_kl) follows the last joint and enters X, Y, Z only.  Returns the
    keys P Q R U V W X Y Z and the starred P* U* X*."""
    n = len(ct)
    base = single_increasing(ca[n - 1], sa[n - 1], ct[n - 1], st[n - 1], ca[n], sa[n])
    return _multi(base, ca, sa, ct, st)


def _multi(base: dict[str, Any], ca: Sequence, sa: Sequence, ct: Sequence, st: Sequence) -> dict[str, Any]:
    """Apply the recursion of appendix 1 from the last joint's single terms ``base`` back to the
    first joint: the keys P Q R U V W X Y Z and the starred P* U* X*."""
    n = len(ct)
    cols = {k: (base[a], base[b], base[c]) for k, (a, b, c) in zip("PUX", LETTERS)}
    star = {"P": None, "U": None, "X": None}
    for p in range(n - 2, -1, -1):
        for k in cols:
            E, Es, F, G = _step(*cols[k], ct[p], st[p], ca[p], sa[p])
            cols[k] = (E, F, G)
            star[k] = Es
    out = {}
    for k, letters in zip("PUX", LETTERS):
        for name, v in zip(letters, cols[k]):
            out[name] = v
        if star[k] is not None:
            out[k + "*"] = star[k]
    return out


def multi_decreasing(ca: Sequence, sa: Sequence, ct: Sequence, st: Sequence) -> dict[str, Any]:
    """Terms ``E_{k j … g f}`` for the decreasing set k > j > … > f (n = len(ct) joints), eq. E.8.

    ``ct[0], st[0]`` belong to the first index k, the last to f; ``ca[p], sa[p]`` is the twist
    *after* joint p in the robot's order (α_kl for p = 0 …) and ``ca[n]`` the twist before f
    (α_ef).  The single-index term on the right of E.8 is the decreasing one (footnote of
    appendix 1).  Geometrically ``[M̄_{k…f}] = [D_l]ᵀ[D_f]`` with the left-handed frames
    ``[D_n] = (a_mn, a_mn × S_n, S_n)``."""
    n = len(ct)
    base = single_decreasing(ca[n], sa[n], ct[n - 1], st[n - 1], ca[n - 1], sa[n - 1])
    return _multi(base, ca, sa, ct, st)


def rotation_product(ca: Sequence, sa: Sequence, ct: Sequence, st: Sequence):
    """``[α_0][θ_0][α_1][θ_1]…[α_{n-1}][θ_{n-1}]`` explicitly (3×3 nested lists)."""
    M = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    for p in range(len(ct)):
        M = matmul(matmul(M, rot_alpha(ca[p], sa[p])), rot_theta(ct[p], st[p]))
    return M


def dual(expr, alphas: Sequence, a: Sequence, thetas: Sequence, S: Sequence):
    """Dual of an LD term (eq. E.9): ``Δ(A) = Σ_U a_U ∂A/∂α_U + Σ_K S_KK ∂A/∂θ_K`` (sympy).

    ``alphas``/``thetas`` are the sympy angle symbols A depends on, ``a``/``S`` the matching
    lengths (m).  Geometrically the dual of a column of ``[M_{i…n}]`` is the moment, about
    ``O_h``, of the line along that axis through ``O_n`` (in ``B_h``): ``Δ[M] = [t]×[M]``."""
    import sympy as sp
    out = 0
    for al, ln in zip(alphas, a):
        out += ln * sp.diff(expr, al)
    for th, ln in zip(thetas, S):
        out += ln * sp.diff(expr, th)
    return out


def term_name(r: int, c: int, indices: Sequence[int], dual: bool = False, bar: bool = False) -> str:
    """The report's name of element (r, c) of ``[M_{i0…i1}]``: ``P123``, ``X12``; duals get a
    0 after the letter (``X0456``, appendix 2), decreasing sets a ``b`` (``Xb32``).  For the
    third column the index set is the one given (it already excludes the last joint).
    Indices of 10 or more are joined with ``_``."""
    letter = LETTERS[c][r]
    sep = "_" if any(i >= 10 for i in indices) else ""
    return letter + ("b" if bar else "") + ("0" if dual else "") + sep.join(str(i) for i in indices)
