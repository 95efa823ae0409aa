"""LD terms: recursions vs explicit matrix products, decreasing sets, duals, derivative rules."""
from __future__ import annotations

import numpy as np
import symengine as se
import sympy as sp

from linearity.dynamics.ld.chain import general_chain
from linearity.dynamics.ld.derivatives import LDAlgebra
from linearity.dynamics.ld.terms import (
    D_THETA,
    LETTERS,
    dual,
    matmul,
    multi_decreasing,
    multi_increasing,
    rot_alpha,
    rot_theta,
    rotation_product,
)


def _rand(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-3, 3, n + 2), rng.uniform(-3, 3, n + 2)


def test_multi_increasing_equals_product():
    for n in range(1, 6):
        al, th = _rand(n, n)
        ca, sa, ct, st = np.cos(al[:n + 1]), np.sin(al[:n + 1]), np.cos(th[:n]), np.sin(th[:n])
        t = multi_increasing(ca, sa, ct, st)
        M = np.array(rotation_product(ca[:n], sa[:n], ct, st))
        M3 = M @ np.array(rot_alpha(ca[n], sa[n]))
        for c in range(2):
            for r in range(3):
                assert abs(t[LETTERS[c][r]] - M[r, c]) < 1e-12
        for r in range(3):
            assert abs(t[LETTERS[2][r]] - M3[r, 2]) < 1e-12


def test_multi_decreasing_is_D_frames():
    """[M̄_{k…f}] = [D_l]ᵀ[D_f], and (X̄,Ȳ,Z̄)_{k…f} = S_{f−1} in D_l (l = k+1)."""
    N = 6
    al, th = _rand(N, 7)  # al[p] = α_{p−1,p}, th[p] = θ_p (p = 1…N+1)

    def RX(a):
        return np.array(rot_alpha(np.cos(a), np.sin(a)), float)

    def RZ(a):
        return np.array(rot_theta(np.cos(a), np.sin(a)), float)
    W = [np.eye(3)]
    for i in range(1, N + 1):
        W.append(W[-1] @ RX(al[i]) @ RZ(th[i]))

    def D(n):
        a, S = W[n - 1][:, 0], W[n][:, 2]
        return np.column_stack([a, np.cross(a, S), S])
    for k, f in [(4, 2), (5, 2), (3, 3), (5, 4)]:
        idx = list(range(k, f - 1, -1))
        ca = [np.cos(al[p + 1]) for p in idx] + [np.cos(al[f])]
        sa = [np.sin(al[p + 1]) for p in idx] + [np.sin(al[f])]
        t = multi_decreasing(ca, sa, [np.cos(th[p]) for p in idx], [np.sin(th[p]) for p in idx])
        R = D(k + 1).T @ D(f)
        for c in range(2):
            for r in range(3):
                assert abs(t[LETTERS[c][r]] - R[r, c]) < 1e-12
        s = D(k + 1).T @ W[f - 1][:, 2]
        for r in range(3):
            assert abs(t[LETTERS[2][r]] - s[r]) < 1e-12


def test_dual_is_moment():
    """Δ[M] (eq. E.9) = [t]×[M], t = O_n − O_h: the dual carries the link lengths and offsets."""
    n = 3
    al = sp.symbols("al1:4")
    th = sp.symbols("t1:4")
    a = sp.symbols("a1:4")
    S = sp.symbols("S1:4")
    M = sp.eye(3)
    T = sp.eye(4)
    for p in range(n):
        Rp = sp.Matrix(rot_alpha(sp.cos(al[p]), sp.sin(al[p]))) * sp.Matrix(rot_theta(sp.cos(th[p]), sp.sin(th[p])))
        M = M * Rp
        step = sp.eye(4)
        step[:3, :3] = Rp
        step[:3, 3] = sp.Matrix([a[p], 0, 0]) + sp.Matrix(rot_alpha(sp.cos(al[p]), sp.sin(al[p]))) * sp.Matrix([0, 0, S[p]])
        T = T * step
    t = T[:3, 3]
    tx = sp.Matrix([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
    vals = dict(zip(al + th + a + S, np.random.default_rng(1).uniform(-2, 2, 12)))
    lhs = (tx * M).subs(vals)
    for r in range(3):
        for c in range(3):
            d = dual(M[r, c], al, a, th, S).subs(vals)
            assert abs(float(d - lhs[r, c])) < 1e-12


def test_derivative_rules_against_direct_differentiation():
    """∂[M_{c…n}]/∂θ_i = [M_{c…i}][dθ][M_{j…n}] and its dual (LD rules, then multiplied out)
    equal the direct derivative d/dθ_i of the multiplied-out element (cos θ, sin θ as functions)."""
    ch = general_chain("RRRR")
    alg = LDAlgebra(ch, "none")
    th = {i: se.Symbol(f"t{i}") for i in range(1, 5)}
    sub = {}
    for i in range(1, 5):
        sub[ch.ct[i]] = se.cos(th[i])
        sub[ch.st[i]] = se.sin(th[i])
    for (i0, i1) in [(1, 4), (2, 4), (1, 3), (2, 3), (3, 3)]:
        for r in range(3):
            for c in range(3):
                for dual_ in (False, True):
                    full = (alg.dmat if dual_ else alg.mat)(i0, i1)[r][c]
                    ref = full.xreplace(sub)
                    sym = (alg.dentry if dual_ else alg.entry)(r, c, i0, i1)
                    for m in range(1, 5):
                        got = alg.full(alg.diff_q(sym, m), reduce=False).xreplace(sub)
                        want = ref.diff(th[m])
                        assert se.expand(got - want) == 0, (i0, i1, r, c, dual_, m)


def test_report_rule_2_27_P():
    """Eq. 2.27 entry by entry: ∂P_{c…n}/∂θ_i = U_{c…i} P_{j…n} − P_{c…i} Q_{j…n}."""
    ch = general_chain("RRRR")
    alg = LDAlgebra(ch, "semi")
    d = alg.d_entry(0, 0, 1, 4, 2)
    expect = alg.entry(0, 1, 1, 2) * alg.entry(0, 0, 3, 4) - alg.entry(0, 0, 1, 2) * alg.entry(1, 0, 3, 4)
    assert se.expand(d - expect) == 0
    assert str(alg.entry(0, 1, 1, 2)) == "U12" and str(alg.entry(1, 0, 3, 4)) == "Q34"


def test_prismatic_dual_derivative():
    """∂Δ[M]/∂S_ii = ∂[M]/∂θ_i for a prismatic joint (E.9)."""
    ch = general_chain("RPR")
    alg = LDAlgebra(ch, "none")
    s = alg.dentry(2, 0, 1, 3)
    got = alg.full(alg.diff_q(s, 2))
    S22 = ch.S[2]
    want = se.expand(alg.dmat(1, 3)[2][0].diff(S22))
    assert se.expand(got - want) == 0
    assert matmul(D_THETA, [[1, 0, 0], [0, 1, 0], [0, 0, 1]])[1][0] == 1


def test_full_level_two_routes_agree():
    """Level full: multiplying out the LD-form C equals C formed from the multiplied-out H."""
    from linearity.dynamics.ld.lagrange import derive
    for kinds in ("RRR", "RPR"):
        eq = derive(general_chain(kinds), "semi")
        a = eq.to_full(method="substitute")
        b = eq.to_full(method="derivative")
        for ra, rb in zip(a.C + [a.G], b.C + [b.G]):
            for x, y in zip(ra, rb):
                assert se.expand(x - y) == 0


def test_symbol_names_match_appendix_1_terms():
    """The derivation's LD symbols (P234, X23, …) expand to the appendix-1 recursion's terms."""
    ch = general_chain("RRRR")
    alg = LDAlgebra(ch, "semi")
    rng = np.random.default_rng(4)
    vals = {s: v for s, v in zip(ch.symbols.values(), rng.uniform(-1, 1, len(ch.symbols)))}
    ca = [ch.ca[p] for p in range(1, 5)]
    sa = [ch.sa[p] for p in range(1, 5)]
    ct = [ch.ct[p] for p in range(1, 5)]
    st = [ch.st[p] for p in range(1, 5)]
    # joints 2..4 (P, U columns) and joints 2..3 with the twist α34 (X column)
    t = multi_increasing(ca[1:4] + [ca[3]], sa[1:4] + [sa[3]], ct[1:4], st[1:4])
    tx = multi_increasing(ca[1:4], sa[1:4], ct[1:3], st[1:3])
    for (r, c), name, ref in [((0, 0), "P234", t["P"]), ((1, 1), "V234", t["V"]), ((2, 0), "R234", t["R"]),
                              ((0, 2), "X23", tx["X"]), ((2, 2), "Z23", tx["Z"])]:
        sym = alg.entry(r, c, 2, 4)
        assert str(sym) == name
        diff = (alg.expansion(sym) - se.expand(ref)).xreplace(vals)
        assert abs(float(diff)) < 1e-12, name
