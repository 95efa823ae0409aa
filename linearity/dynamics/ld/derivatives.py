"""LD terms as symbols, their expansions, and the LD derivative rules (report eq. 2.21–2.34).

An *LD symbol* stands for element (r, c) of ``[M_{i0…i1}] = Π_{p=i0}^{i1} [α_{p-1,p}][θ_p]``
(the rotation from ``B_{i1}`` to ``B_{i0-1}``), or of its dual ``Δ[M_{i0…i1}]`` (eq. E.9).
All derivatives follow from ``d[θ]/dθ = [dθ][θ]`` (eq. 2.23):

* ``∂[M_{c…n}]/∂θ_i = [M_{c…i}][dθ][M_{i+1…n}]`` (eq. 2.26, which gives 2.27–2.34 entry by
  entry: ``∂P_{c…n}/∂θ_i = U_{c…i}P_{j…n} − P_{c…i}Q_{j…n}`` etc.);
* ``Δ`` is a derivation with constant coefficients, so
  ``∂Δ[M]/∂θ_i = Δ[M_{c…i}][dθ][M_{j…n}] + [M_{c…i}][dθ]Δ[M_{j…n}]``;
* for a prismatic joint i, ``∂Δ[M]/∂S_ii = ∂[M]/∂θ_i`` (straight from E.9).

The dual of ``[M_{i0…i1}]`` is ``[t]×[M]`` with t = ``O_{i1} − O_{i0−1}`` in ``B_{i0−1}``
(dual-number rotation: each ``[α̂][θ̂]`` carries ``a`` and ``S``).

Expansion levels: in ``semi`` a dual is written out in LD terms
(``Δ[M] = Σ_p a_p [M_{i0…p−1}][dα][M_{p…i1}] + S_pp [M_{i0…p}][dθ][M_{p+1…i1}]``); in
``none`` it stays a dual symbol (``X0456``).  An element whose expansion is a single
monomial (``P_i = c_i``, zeros of numeric chains) is never given a symbol.
"""
from __future__ import annotations

import contextlib

import symengine as se

from .chain import SymChain
from .terms import D_ALPHA, D_THETA, rot_alpha, rot_theta, term_name

_ZERO = se.Integer(0)
_ONE = se.Integer(1)
_EYE = [[_ONE, _ZERO, _ZERO], [_ZERO, _ONE, _ZERO], [_ZERO, _ZERO, _ONE]]


def nterms(e) -> int:
    """Number of terms of an (expanded) expression; 0 for zero."""
    if e == 0:
        return 0
    return len(e.args) if isinstance(e, se.Add) else 1


def max_coefficient(e) -> float:
    """Largest |numeric coefficient| of the terms of ``e`` (0 for 0)."""
    if e == 0:
        return 0.0
    d = e.as_coefficients_dict() if isinstance(e, se.Add) else {e: 1}
    vals = []
    for c in d.values():
        with contextlib.suppress(TypeError, RuntimeError):
            vals.append(abs(float(c)))
    return max(vals, default=0.0)


def chop(e, rel: float = 1e-12, big: float | None = None):
    """Drop the terms whose floating-point coefficient is below ``rel × big`` (``big``: the
    largest coefficient of ``e``, or a scale given for a whole set of equations).  These are
    cancellation residues of numeric chains (the report's REDUCE runs dropped terms below
    1E-10 in ``rounded`` mode for the same reason).  Exact coefficients are never dropped."""
    if e == 0:
        return e
    d = e.as_coefficients_dict() if isinstance(e, se.Add) else None
    if d is None:
        if big is not None:
            c = e.as_coefficients_dict()
            (m, k), = c.items()
            if isinstance(k, se.RealDouble) and abs(float(k)) < rel * big:
                return se.Integer(0)
        return e
    if not any(isinstance(c, se.RealDouble) for c in d.values()):
        return e
    big = max_coefficient(e) if big is None else big
    keep = [c * m for m, c in d.items() if not (isinstance(c, se.RealDouble) and abs(float(c)) < rel * big)]
    return se.Add(*keep) if len(keep) != len(d) else e


def chop_all(H, C, G, rel: float = 1e-12):
    """:func:`chop` every entry of H, C, G against the largest coefficient of all of them."""
    big = max([max_coefficient(e) for row in H for e in row] + [max_coefficient(e) for row in C for e in row]
              + [max_coefficient(e) for e in G] + [0.0])
    n = len(H)
    return ([[chop(H[i][j], rel, big) for j in range(n)] for i in range(n)],
            [[chop(e, rel, big) for e in row] for row in C], [chop(e, rel, big) for e in G])


def _mm(A, B):
    return [[se.expand(sum((A[r][k] * B[k][c] for k in range(3) if A[r][k] != 0 and B[k][c] != 0), _ZERO))
             for c in range(3)] for r in range(3)]


def _add(A, B):
    return [[se.expand(A[r][c] + B[r][c]) for c in range(3)] for r in range(3)]


def _scale(A, k):
    return [[se.expand(k * A[r][c]) for c in range(3)] for r in range(3)]


class LDAlgebra:
    """Registry of LD symbols of one chain: names, expansions, derivatives."""

    def __init__(self, chain: SymChain, mode: str = "semi"):
        if mode not in ("semi", "none"):
            raise ValueError("mode is 'semi' or 'none' (full = semi, then expanded)")
        self.ch = chain
        self.mode = mode
        self._mat: dict = {}
        self._dmat: dict = {}
        self._ent: dict = {}
        self._dent: dict = {}
        #: symbol → (kind 'ent'|'dual', r, c, i0, i1)
        self.info: dict = {}
        self.cos_of = chain.joint_cos
        self.sin_of = chain.joint_sin
        self.var_of = chain.joint_var

    # ------------------------------------------------------------------ expansions
    def link(self, p: int):
        """``[α_{p-1,p}][θ_p]`` expanded."""
        ch = self.ch
        return _mm(rot_alpha(ch.ca[p], ch.sa[p]), rot_theta(ch.ct[p], ch.st[p]))

    def mat(self, i0: int, i1: int):
        """``[M_{i0…i1}]`` fully expanded in cosines and sines (recursion E.7: prepend one link)."""
        if i1 < i0:
            return _EYE
        key = (i0, i1)
        if key not in self._mat:
            self._mat[key] = self.link(i0) if i0 == i1 else _mm(self.link(i0), self.mat(i0 + 1, i1))
        return self._mat[key]

    def dmat(self, i0: int, i1: int):
        """``Δ[M_{i0…i1}]`` fully expanded (product rule of the dual, eq. E.9)."""
        if i1 < i0:
            return [[_ZERO] * 3 for _ in range(3)]
        key = (i0, i1)
        if key not in self._dmat:
            ch = self.ch
            A = rot_alpha(ch.ca[i0], ch.sa[i0])
            T = rot_theta(ch.ct[i0], ch.st[i0])
            dA = _add(_scale(_mm(_mm(D_ALPHA, A), T), ch.a[i0]), _scale(_mm(_mm(A, D_THETA), T), ch.S[i0]))
            if i0 == i1:
                self._dmat[key] = dA
            else:
                self._dmat[key] = _add(_mm(dA, self.mat(i0 + 1, i1)), _mm(self.link(i0), self.dmat(i0 + 1, i1)))
        return self._dmat[key]

    # ------------------------------------------------------------------ symbols
    def _indices(self, c: int, i0: int, i1: int):
        return list(range(i0, i1 + 1)) if c < 2 else list(range(i0, i1))

    def entry(self, r: int, c: int, i0: int, i1: int):
        """Element (r, c) of ``[M_{i0…i1}]``: an LD symbol, or its expansion if a monomial."""
        if i1 < i0:
            return _EYE[r][c]
        key = (r, c, i0, i1)
        if key not in self._ent:
            e = self.mat(i0, i1)[r][c]
            if nterms(e) <= 1:
                self._ent[key] = e
            else:
                s = se.Symbol(term_name(r, c, self._indices(c, i0, i1)))
                self.info[s] = ("ent", r, c, i0, i1)
                self._ent[key] = s
        return self._ent[key]

    def dentry(self, r: int, c: int, i0: int, i1: int):
        """Element (r, c) of ``Δ[M_{i0…i1}]``: a dual symbol (``none``), LD terms (``semi``),
        or the expansion when it is a monomial."""
        if i1 < i0:
            return _ZERO
        key = (r, c, i0, i1)
        if key not in self._dent:
            e = self.dmat(i0, i1)[r][c]
            if nterms(e) <= 1:
                out = e
            elif self.mode == "none":
                out = se.Symbol(term_name(r, c, self._indices(c, i0, i1), dual=True))
                self.info[out] = ("dual", r, c, i0, i1)
            else:
                out = self.semi_dual(r, c, i0, i1)
            self._dent[key] = out
        return self._dent[key]

    def semi_dual(self, r: int, c: int, i0: int, i1: int):
        """``Δ`` of an element written in LD terms (level ``semi``)."""
        ch = self.ch
        out = _ZERO
        for p in range(i0, i1 + 1):
            # a_p [M_{i0..p-1}][dα][M_{p..i1}]:  (A dα B)[r][c] = A[r][2]B[1][c] − A[r][1]B[2][c]
            if ch.a[p] != 0:
                out += ch.a[p] * (self.entry(r, 2, i0, p - 1) * self.entry(1, c, p, i1)
                                  - self.entry(r, 1, i0, p - 1) * self.entry(2, c, p, i1))
            if ch.S[p] != 0:
                out += ch.S[p] * self._dtheta_product(r, c, i0, p, i1)
        return se.expand(out)

    def _dtheta_product(self, r, c, i0, m, i1, dual_left=False, dual_right=False):
        """``([M_{i0…m}][dθ][M_{m+1…i1}])[r][c] = A[r][1]B[0][c] − A[r][0]B[1][c]``."""
        A = self.dentry if dual_left else self.entry
        B = self.dentry if dual_right else self.entry
        return A(r, 1, i0, m) * B(0, c, m + 1, i1) - A(r, 0, i0, m) * B(1, c, m + 1, i1)

    # ------------------------------------------------------------------ derivative rules
    def d_entry(self, r, c, i0, i1, m):
        """∂(element of [M_{i0…i1}])/∂θ_m by eq. 2.26."""
        if not (i0 <= m <= i1) or (c == 2 and m == i1):
            return _ZERO
        return self._dtheta_product(r, c, i0, m, i1)

    def d_dentry(self, r, c, i0, i1, m):
        """∂(element of Δ[M_{i0…i1}])/∂θ_m = Δ of eq. 2.26."""
        if not (i0 <= m <= i1) or (c == 2 and m == i1):
            return _ZERO
        return (self._dtheta_product(r, c, i0, m, i1, dual_left=True)
                + self._dtheta_product(r, c, i0, m, i1, dual_right=True))

    def dsym(self, s, m: int):
        """Derivative of one symbol with respect to joint variable q_m."""
        kind = self.ch.kinds[m - 1]
        if kind == "revolute":
            if self.cos_of.get(s) == m:
                return -self.ch.st[m]
            if self.sin_of.get(s) == m:
                return self.ch.ct[m]
            inf = self.info.get(s)
            if inf is None:
                return _ZERO
            k, r, c, i0, i1 = inf
            return self.d_entry(r, c, i0, i1, m) if k == "ent" else self.d_dentry(r, c, i0, i1, m)
        # prismatic
        if self.var_of.get(s) == m:
            return _ONE
        inf = self.info.get(s)
        if inf is None or inf[0] == "ent":
            return _ZERO
        _, r, c, i0, i1 = inf
        return self.d_entry(r, c, i0, i1, m)

    def diff_q(self, e, m: int):
        """∂e/∂q_m by the chain rule over the symbols of e, each by the LD rules."""
        out = _ZERO
        for s in e.free_symbols:
            ds = self.dsym(s, m)
            if ds != 0:
                out += e.diff(s) * ds
        return se.expand(out)

    # ------------------------------------------------------------------ full expansion
    def expansion(self, s):
        """The cos/sin expansion of an LD symbol."""
        k, r, c, i0, i1 = self.info[s]
        return self.mat(i0, i1)[r][c] if k == "ent" else self.dmat(i0, i1)[r][c]

    def full(self, e, reduce: bool = True):
        """Substitute every LD symbol by its expansion and multiply out (level ``full``);
        with ``reduce``, ``sin² → 1 − cos²`` as in the report's REDUCE listings."""
        sub = {s: self.expansion(s) for s in e.free_symbols if s in self.info}
        out = se.expand(e.xreplace(sub)) if sub else se.expand(e)
        return self.reduce_sin2(out) if reduce else out

    def trig_pairs(self):
        """(cos, sin) symbol pairs of the joint angles and of the symbolic twists."""
        ch = self.ch
        out = []
        for i in range(1, ch.n + 1):
            for c, s in ((ch.ct[i], ch.st[i]), (ch.ca[i], ch.sa[i])):
                if isinstance(c, se.Symbol) and isinstance(s, se.Symbol):
                    out.append((c, s))
        return out

    def reduce_sin2(self, e):
        """Rewrite every ``s**k`` (k ≥ 2) as ``s**(k mod 2) (1 − c²)**(k div 2)`` and expand."""
        pairs = {s: c for c, s in self.trig_pairs()}
        if not pairs or e == 0:
            return e
        terms = e.args if isinstance(e, se.Add) else (e,)
        out, changed = [], False
        for t in terms:
            pw = t.as_powers_dict()
            hit = [s for s in pairs if pw.get(s, 0) >= 2]
            if not hit:
                out.append(t)
                continue
            changed = True
            rest = _ONE
            for b, k in pw.items():
                rest = rest * b ** (k % 2) * (1 - pairs[b] ** 2) ** (k // 2) if b in pairs and k >= 2 else rest * b ** k
            out.append(rest)
        return se.expand(se.Add(*out)) if changed else e
