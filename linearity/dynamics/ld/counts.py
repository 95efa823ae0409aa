"""Term counts of LD-form and expanded expressions: the report's size claims (§2.3,
docs/method.md §4).

Counting convention: a term is one monomial of a collected polynomial; in LD form the LD
terms and duals (``X0456``) count as single symbols and ``q̇_i q̇_j`` as one factor;
*expanded* means every LD symbol replaced by its cosines and sines of θ and α, products
multiplied out and like terms collected, ``sin² = 1 − cos²`` not applied unless asked
(appendix 2's listing keeps both ``SIN(T3)**2`` and ``COS(T3)**2``).
"""
from __future__ import annotations

from collections.abc import Callable

import symengine as se

from .chain import general_chain, make_chain
from .derivatives import LDAlgebra, nterms
from .dh import DHJoint, DHTable
from .grouping import group
from .lagrange import Equations, derive, kinetic_energy_ld


def point_mass_energy(k: int, n: int = 6) -> dict:
    """Terms of ``½ m_k v_k·v_k`` of a point mass at ``O_k`` of a general nR arm (every
    kinematic dimension symbolic).

    Returns ``ld_form`` (terms in LD form), ``expanded_before_collecting`` (Σ over the LD-form
    terms of the product of their LD factors' expanded sizes, as the report counted),
    ``ld_symbols``, and for k ≤ 4 ``expanded_collected`` (with and without
    ``sin² → 1 − cos²``: ``expanded_collected_sin2_reduced``)."""
    ch = general_chain("R" * n)
    alg = LDAlgebra(ch, "none")
    qd = [se.Symbol(f"Q{i}") for i in range(1, n + 1)]
    E = se.expand(kinetic_energy_ld(alg, k, qd, parts=("m",)))
    terms = E.args if isinstance(E, se.Add) else (E,)
    before = 0
    for t in terms:
        c = 1
        for b, e in t.as_powers_dict().items():
            if b in alg.info:
                c *= nterms(alg.expansion(b)) ** int(e)
        before += c
    out: dict = {"ld_form": nterms(E), "expanded_before_collecting": before,
                 "ld_symbols": sorted(str(s) for s in E.free_symbols if s in alg.info)}
    if k <= 4:
        out["expanded_collected"] = nterms(alg.full(E, reduce=False))
        out["expanded_collected_sin2_reduced"] = nterms(alg.full(E, reduce=True))
    return out


def equation_counts(eq: Equations, f: Callable = lambda e: e) -> dict[str, int]:
    """Terms of H (upper triangle and all), C and G of ``eq``, each entry passed through ``f``
    first (e.g. full expansion)."""
    n = eq.n
    Hu = sum(nterms(f(eq.H[i][j])) for i in range(n) for j in range(i, n))
    Hl = sum(nterms(f(eq.H[i][j])) for i in range(n) for j in range(i))
    C = sum(nterms(f(e)) for r in eq.C for e in r)
    G = sum(nterms(f(e)) for e in eq.G)
    return {"H_upper": Hu, "C": C, "G": G, "total_H_upper": Hu + C + G, "total_H_all": Hu + Hl + C + G}


def general_3r_equations() -> dict[str, dict[str, int]]:
    """Term counts of H, C, G of a general 3R arm (every α, a, S and the gravity direction
    symbolic) at the levels ``none``, ``semi``, ``full`` (and ``full`` with
    ``sin² → 1 − cos²``), with and without grouping; keys ``"<level>, <grouping>"``."""
    tab = DHTable([DHJoint("revolute", "sym", "sym", "sym", 0.0) for _ in range(3)], name="general 3R")
    base = make_chain(tab)
    pi_g, _ = group(base)
    grouped = make_chain(tab, pi_symbols=pi_g)
    out = {}
    for label, ch in (("no grouping", base), ("grouping", grouped)):
        for level in ("none", "semi"):
            out[f"{level}, {label}"] = equation_counts(derive(ch, level))
        eq = derive(ch, "semi")
        out[f"full, {label}"] = equation_counts(eq, lambda e, eq=eq: eq.alg.full(e, reduce=False))
        out[f"full sin²→1−cos², {label}"] = equation_counts(eq, lambda e, eq=eq: eq.alg.full(e, reduce=True))
    return out
