"""Exact box inner products of factored entries: ``⟨f g⟩ = (1/V)∫_R f g dV`` as bilinear
forms over the parameter columns, in time polynomial in the number of joints.

Entries are sums of terms (:mod:`linearity.dynamics.factored`): a row vector built from one
small matrix factor per joint along an ancestor chain, paired with composite parameters
``π^c_d`` (the CRBA recursion) or directly with a column group.

Algorithm.  Over the box, each joint's raw basis has an orthonormal transform ``R_k``
(:func:`linearity.dynamics.integrate.orthonormal_transform`, first function the constant 1); a factor
becomes ``W̃_k[b] = Σ_c R_k[b,c] W_k[c]`` and, because every joint occurs at most once in a
term, for two terms the integral of a product of factors is a product of per-joint integrals:

* a joint in both terms: ``E[W^fᵀ X W^g] = Σ_b W̃^f[b]ᵀ X W̃^g[b]`` (exact: orthonormality);
* a joint in one term only: its mean ``W̃[0]``.

So ``X = E[h_fᵀ h_g]`` is a left-to-right sweep over the joints of the two heads with a
state of at most 10×10 numbers (the *pair sweep*).  Composite parameters are expanded on
the way down the tree: for links n, m with lowest common ancestor x, the block (n, m) is
``Λ̄_{x→n}ᵀ E[F_xᵀ G_x] Λ̄_{x→m}`` (joints below x are in one term only), and the pair states
``E[F_xᵀ G_x]`` pass to children by the same paired-factor rule with Λ.  Every step is exact;
the only error is rounding.  Cost: O(depth) small products per pair of terms, O(N³) terms,
so O(N⁴) to O(N⁵) flops for a chain; memory O(N²) blocks plus the (10N+1)² result.

The primitive is :func:`inner` (two entries, not necessarily equal; the cross-Gram); the
Linearity Index sums many self-products through :class:`GramBuilder` (the same code).
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..dynamics import basis as B
from ..dynamics.factored import CONST, Factored, Term
from ..dynamics.integrate import orthonormal_transform

#: targets of pair items: ("D", x) for the paired state at node x (expanded over sub(x)²),
#: or (rowop, colop) with ops ("sub", d) = Ψ_d, ("excl", c) = Ψ_{parent(c)} − Λ̄_c Ψ_c,
#: ("key", k) = the column group k.
Target = tuple


class GramBuilder:
    """Exact inner products over the box ``region`` (N×2) for one :class:`Factored`.

    Columns: link n occupies ``[10n, 10n+10)``; then each extra column group of ``groups``
    (key → width, e.g. ``("spring", s)`` → 16 designed-spring features), in order; the last
    column is :data:`CONST` (the ``1`` of ``z = [π, σ, 1]``).  Without groups ``ncols = P + 1``
    and ``z = π̃ = [π, 1]``."""

    def __init__(self, fa: Factored, region: np.ndarray, groups: dict | None = None,
                 at: dict[int, float] | None = None):
        """``at``: joints held at a value (0-based joint → rad or m) instead of averaged: then
        :meth:`mean` gives the conditional mean ``E[f | q_j = x]`` (only the means are valid)."""
        self.fa = fa
        self.n = n = fa.n
        self.P = 10 * n
        #: column slice of every extra group (after π, before CONST)
        self.groups: dict = {}
        col = self.P
        for key, width in (groups or {}).items():
            self.groups[key] = slice(col, col + int(width))
            col += int(width)
        self.ncols = col + 1
        self.R = [orthonormal_transform(k, float(lo), float(hi)) for k, (lo, hi) in zip(fa.kinds, region)]
        for j, x in (at or {}).items():   # row 0 (the mean functional) becomes evaluation at x
            self.R[j] = np.zeros_like(self.R[j])
            self.R[j][0] = B.evaluate(fa.kinds[j], float(x))
        self._wt: dict[int, np.ndarray] = {}
        if fa.has_kinematics:
            self._lamt = [self.wt(fid) for fid in fa._lam]
            self._lbar = [w[0] for w in self._lamt]
            psi: list = [None] * n
            for d in reversed(range(n)):
                p = np.zeros((10, self.ncols))
                p[:, 10 * d:10 * d + 10] = np.eye(10)
                for c in fa.children[d]:
                    p += self._lbar[c] @ psi[c]
                psi[d] = p
            self.psi = psi
            self.phi = [self._lbar[c] @ psi[c] for c in range(n)]

    # ------------------------------------------------------------------ factors
    def wt(self, fid: int) -> np.ndarray:
        """Orthonormal-basis factor ``W̃`` (basis, Din, Dout) of factor ``fid``."""
        w = self._wt.get(fid)
        if w is None:
            j, W = self.fa.factors[fid]
            w = np.tensordot(self.R[j], W, axes=(1, 0))
            self._wt[fid] = w
        return w

    def _sites(self, t: Term, extra: Sequence[int] = ()) -> dict[int, np.ndarray]:
        out = {self.fa.factors[fid][0]: self.wt(fid) for fid in t.sites}
        for k in extra:
            out[k] = self._lamt[k]
        return out

    def head_mean(self, t: Term) -> np.ndarray:
        h = t.v0
        for fid in t.sites:
            h = h @ self.wt(fid)[0]
        return h

    def op(self, op: tuple) -> np.ndarray:
        kind, k = op
        if kind == "sub":
            return self.psi[k]
        if kind == "excl":
            return self.psi[self.fa.parent[k]] - self.phi[k]
        sel = self.key_slice(k)
        out = np.zeros((sel.stop - sel.start, self.ncols))
        out[:, sel] = np.eye(sel.stop - sel.start)
        return out

    def key_slice(self, key) -> slice:
        """Columns of a term key: a link index, an extra group's key, or :data:`CONST`."""
        if key == CONST:
            return slice(self.ncols - 1, self.ncols)
        if isinstance(key, (int, np.integer)):
            return slice(10 * key, 10 * key + 10)
        return self.groups[key]

    def mean(self, terms: list[Term]) -> np.ndarray:
        """``⟨f⟩`` of an entry as a linear form over the columns (ncols,)."""
        out = np.zeros(self.ncols)
        for t in terms:
            h = self.head_mean(t)
            if t.mode == "composite":
                out += h @ self.psi[t.index]
            else:
                out[self.key_slice(t.key)] += h
        return out

    # ------------------------------------------------------------------ the pair sweep
    def _sweep(self, f: Term, g: Term, fx: Sequence[int] = (), record: Sequence[int] = ()):
        """``X = E[h_fᵀ h_g]`` (f extended by Λ factors on joints ``fx``) and the states
        frozen on f's side after each joint in ``record`` (later joints: g's mean only)."""
        fs = self._sites(f, fx)
        gs = self._sites(g)
        rec = set(record)
        X = np.outer(f.v0, g.v0)
        frozen = None
        out_frozen = []
        for k in sorted(set(fs) | set(gs) | rec):
            wf = fs.get(k)
            wg = gs.get(k)
            if wg is not None and frozen is not None:
                frozen = frozen @ wg[0]
            if wf is not None:
                if wg is not None:
                    nb, a, b = wf.shape
                    T = X @ wg
                    X = wf.reshape(nb * a, b).T @ T.reshape(nb * a, -1)
                else:
                    X = wf[0].T @ X
            elif wg is not None:
                X = X @ wg[0]
            if k in rec:
                frozen = X[None].copy() if frozen is None else np.concatenate([frozen, X[None]])
                out_frozen.append(k)
        return X, (list(frozen) if frozen is not None else [])

    def _chain(self, f: Term, g: Term, af: int, ag: int, end: Target, col: tuple) -> list:
        path = self.fa.path(af, ag) if ag != af else []
        record = [af] + path[:-1]
        X, frozen = self._sweep(f, g, path, record if path else [])
        items = [(end, X)]
        for t, Y in enumerate(frozen):
            items.append(((("excl", path[t]), col), Y))
        return items

    def pair(self, f: Term, g: Term) -> list:
        """Items ``(target, M)`` whose expansion is the bilinear form ``E[f gᵀ]``."""
        fa = self.fa
        if f.mode == "composite":
            af = f.index
            if g.mode == "composite":
                ag = g.index
                if fa.is_ancestor(af, ag):
                    return self._chain(f, g, af, ag, ("D", ag), ("sub", ag))
                if fa.is_ancestor(ag, af):
                    return _transpose(self.pair(g, f))
                X, _ = self._sweep(f, g)
                return [((("sub", af), ("sub", ag)), X)]
            last = fa.factors[g.sites[-1]][0] if g.sites else -1
            if last >= 0 and fa.is_ancestor(af, last):
                return self._chain(f, g, af, last, (("sub", last), ("key", g.key)), ("key", g.key))
            X, _ = self._sweep(f, g)
            return [((("sub", af), ("key", g.key)), X)]
        if g.mode == "composite":
            return _transpose(self.pair(g, f))
        X, _ = self._sweep(f, g)
        return [((("key", f.key), ("key", g.key)), X)]

    def entry_items(self, terms: list[Term]) -> dict:
        """Items of ``E[f fᵀ]`` for one entry, merged by target.  Cross pairs are counted
        twice on one side: the expansion is symmetric only after :func:`symmetrise`."""
        acc: dict = {}
        for a, f in enumerate(terms):
            for b in range(a, len(terms)):
                s = 1.0 if a == b else 2.0
                for tgt, M in self.pair(f, terms[b]):
                    add_item(acc, tgt, s * M)
        return acc

    def cross_items(self, f_terms: list[Term], g_terms: list[Term]) -> dict:
        acc: dict = {}
        for f in f_terms:
            for g in g_terms:
                for tgt, M in self.pair(f, g):
                    add_item(acc, tgt, M)
        return acc

    # ------------------------------------------------------------------ expansion
    def expand(self, items: dict) -> np.ndarray:
        """The (ncols × ncols) matrix of merged items."""
        fa = self.fa
        Q = np.zeros((self.ncols, self.ncols))
        D: dict[int, np.ndarray] = {}
        for tgt, M in items.items():
            if tgt[0] == "D":
                D[tgt[1]] = M
                continue
            (rk, r), (ck, c) = tgt
            if rk == "key" and ck == "key":
                Q[self.key_slice(r), self.key_slice(c)] += M
            elif ck == "key":
                Q[:, self.key_slice(c)] += self.op(tgt[0]).T @ M
            elif rk == "key":
                Q[self.key_slice(r), :] += M @ self.op(tgt[1])
            else:
                Q += self.op(tgt[0]).T @ M @ self.op(tgt[1])
        if D:
            fin: dict[int, np.ndarray] = {}
            for x in range(self.n):
                p = fa.parent[x]
                cur = D.get(x)
                if p >= 0 and p in fin:
                    w = self._lamt[x]
                    nb, a, b = w.shape
                    T = fin[p] @ w
                    prop = w.reshape(nb * a, b).T @ T.reshape(nb * a, -1)
                    cur = prop if cur is None else cur + prop
                if cur is not None:
                    fin[x] = cur
            for x, M in fin.items():
                Q += self.psi[x].T @ M @ self.psi[x]
                for c in fa.children[x]:
                    Q -= self.phi[c].T @ M @ self.phi[c]
        return Q

    # ------------------------------------------------------------------ values at π
    def kernels(self, pit: np.ndarray) -> Kernels:
        return Kernels(self, pit)


class Kernels:
    """Per-target contractions with one ``π̃`` (for per-entry values without expansion)."""

    def __init__(self, gb: GramBuilder, pit: np.ndarray):
        self.gb = gb
        self.pit = pit
        self._vec: dict = {}
        self._gam: dict = {}
        if gb.fa.has_kinematics:
            fa = gb.fa
            n = gb.n
            mu = [gb.psi[d] @ pit for d in range(n)]
            gam: list = [None] * n
            for x in reversed(range(n)):
                s = mu[x]
                G = np.outer(s, s)
                for c in fa.children[x]:
                    v = gb._lbar[c] @ mu[c]
                    G -= np.outer(v, v)
                    w = gb._lamt[c]
                    G += np.einsum("bij,jk,blk->il", w, gam[c], w)
                gam[x] = G
            self._gamma = gam

    def vec(self, op: tuple) -> np.ndarray:
        v = self._vec.get(op)
        if v is None:
            v = self.gb.op(op) @ self.pit
            self._vec[op] = v
        return v

    def value(self, items: dict) -> float:
        """``π̃ᵀ expand(items) π̃``."""
        tot = 0.0
        for tgt, M in items.items():
            if tgt[0] == "D":
                tot += float(np.vdot(M, self._gamma[tgt[1]]))
            else:
                tot += float(self.vec(tgt[0]) @ M @ self.vec(tgt[1]))
        return tot


def add_item(acc: dict, tgt: Target, M: np.ndarray) -> None:
    if tgt in acc:
        acc[tgt] = acc[tgt] + M
    else:
        acc[tgt] = M


def _transpose(items: list) -> list:
    out = []
    for tgt, M in items:
        if tgt[0] == "D":
            out.append((tgt, M.T))
        else:
            out.append(((tgt[1], tgt[0]), M.T))
    return out


def symmetrise(Q: np.ndarray) -> np.ndarray:
    return 0.5 * (Q + Q.T)


def inner(fa: Factored, region: np.ndarray, f_terms: list[Term], g_terms: list[Term]) -> np.ndarray:
    """The exact cross-Gram ``M`` of two entries over the box: ``⟨f g⟩ = π̃ᵀ M π̃`` with
    ``π̃ = [π, 1]`` ((10N+1)², not symmetric in general; ``M`` for ``(f, g)`` is the
    transpose of ``M`` for ``(g, f)``).  ``⟨·⟩`` is the mean over the box (∫/V)."""
    gb = GramBuilder(fa, region)
    return gb.expand(gb.cross_items(f_terms, g_terms))
