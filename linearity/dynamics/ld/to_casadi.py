"""A small symengine → CasADi translator, and CasADi values of the LD symbols of a chain."""
from __future__ import annotations

import casadi as ca
import symengine as se

from .derivatives import LDAlgebra


class Translator:
    """Translate symengine expressions to CasADi SX given values for the symbols (memoised)."""

    def __init__(self, env: dict):
        self.env = dict(env)
        self.cache: dict = {}

    def __call__(self, e):
        if not isinstance(e, se.Basic):
            return ca.SX(float(e))
        c = self.cache.get(e)
        if c is not None:
            return c
        if isinstance(e, se.Symbol):
            if e not in self.env:
                raise KeyError(f"no value for symbol {e}")
            v = self.env[e]
        elif e.is_Number:
            v = ca.SX(float(e))
        elif isinstance(e, se.Add):
            args = [self(a) for a in e.args]
            v = args[0]
            for a in args[1:]:
                v = v + a
        elif isinstance(e, se.Mul):
            args = [self(a) for a in e.args]
            v = args[0]
            for a in args[1:]:
                v = v * a
        elif isinstance(e, se.Pow):
            b, x = e.args
            bb = self(b)
            if x.is_Integer and int(x) >= 0:
                k = int(x)
                v = ca.SX(1.0)
                for _ in range(k):
                    v = v * bb
            else:
                v = bb ** self(x)
        else:
            name = type(e).__name__.lower()
            fn = {"cos": ca.cos, "sin": ca.sin, "sqrt": ca.sqrt, "exp": ca.exp, "log": ca.log}.get(name)
            if fn is None:
                raise TypeError(f"cannot translate {type(e).__name__} to CasADi")
            v = fn(self(e.args[0]))
        self.cache[e] = v
        return v


def casadi_mats(alg: LDAlgebra, env: dict):
    """CasADi values of ``[M_{i0…i1}]`` and ``Δ[M_{i0…i1}]`` for the LD symbols of ``alg``,
    computed by the product recursion (not from the expansions)."""
    ch = alg.ch
    tr = Translator(env)
    n = ch.n

    def link(p):
        c, s, ct, st = tr(ch.ca[p]), tr(ch.sa[p]), tr(ch.ct[p]), tr(ch.st[p])
        A = ca.SX.zeros(3, 3)
        A[0, 0], A[0, 1] = ct, -st
        A[1, 0], A[1, 1], A[1, 2] = c * st, c * ct, -s
        A[2, 0], A[2, 1], A[2, 2] = s * st, s * ct, c
        return A

    dth = ca.SX(ca.DM([[0, -1, 0], [1, 0, 0], [0, 0, 0]]))
    dal = ca.SX(ca.DM([[0, 0, 0], [0, 0, -1], [0, 1, 0]]))
    L = {p: link(p) for p in range(1, n + 1)}
    M, D = {}, {}

    def mat(i0, i1):
        if (i0, i1) not in M:
            M[(i0, i1)] = L[i0] if i0 == i1 else ca.mtimes(L[i0], mat(i0 + 1, i1))
        return M[(i0, i1)]

    def dmat(i0, i1):
        if (i0, i1) not in D:
            dA = tr(ch.a[i0]) * ca.mtimes(dal, L[i0]) + tr(ch.S[i0]) * ca.mtimes(L[i0], dth)  # [α][θ][dθ] = [α][dθ][θ]
            D[(i0, i1)] = dA if i0 == i1 else (ca.mtimes(dA, mat(i0 + 1, i1)) + ca.mtimes(L[i0], dmat(i0 + 1, i1)))
        return D[(i0, i1)]

    vals = {}
    for s, (k, r, c, i0, i1) in alg.info.items():
        vals[s] = (mat(i0, i1) if k == "ent" else dmat(i0, i1))[r, c]
    return vals
