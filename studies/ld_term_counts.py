"""The report's size claims for the Lipkin-Duffy notation (docs/method.md §4, report §2.3), reproduced.

1. Kinetic energy of a point mass m3 at O_3 of a general 6R arm (only the ½ m v·v part,
   every kinematic dimension symbolic): terms in LD form vs fully expanded (report: 9 vs 103).
2. The same for m6 at O_6: LD form vs expanded *before collecting* (report: 45 vs 640,306; the
   report got the second number from the term counts of the LD elements, without expanding:
   the product of the expanded sizes of the two LD factors of every LD-form term, summed).
3. All equations (H, C, G) of a general 3R arm with no numeric dimension: LD + grouping vs
   neither (report: 409 vs 1,229), under several counting conventions.

Counting convention of this toolkit: a term is one monomial of a collected polynomial; in LD
form the LD terms and duals (``X0456``) count as single symbols and q̇_i q̇_j as one factor;
``expanded`` means every LD symbol replaced by its cosines/sines of θ and α, products
multiplied out and like terms collected, ``sin² = 1 − cos²`` not applied (appendix 2's
listing keeps both SIN(T3)**2 and COS(T3)**2).

Run: ``python studies/ld_term_counts.py [--json]``.
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import symengine as se

from linearity.ld.chain import general_chain, make_chain
from linearity.ld.derivatives import LDAlgebra, nterms
from linearity.ld.dh import DHJoint, DHTable
from linearity.ld.grouping import group
from linearity.ld.lagrange import derive, kinetic_energy_ld


def point_mass_energy(k: int, n: int = 6) -> dict:
    """½ m_k v_k·v_k of a point mass at O_k of a general nR arm: LD-form and expanded counts."""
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
    out = {"ld_form": nterms(E), "expanded_before_collecting": before,
           "ld_symbols": sorted(str(s) for s in E.free_symbols if s in alg.info)}
    if k <= 4:
        out["expanded_collected"] = nterms(alg.full(E, reduce=False))
        out["expanded_collected_sin2_reduced"] = nterms(alg.full(E, reduce=True))
    return out


def _counts(eq, f=lambda e: e) -> dict:
    n = eq.n
    Hu = sum(nterms(f(eq.H[i][j])) for i in range(n) for j in range(i, n))
    Hl = sum(nterms(f(eq.H[i][j])) for i in range(n) for j in range(i))
    C = sum(nterms(f(e)) for r in eq.C for e in r)
    G = sum(nterms(f(e)) for e in eq.G)
    return {"H_upper": Hu, "C": C, "G": G, "total_H_upper": Hu + C + G, "total_H_all": Hu + Hl + C + G}


def general_3r_equations() -> dict:
    """Term counts of H, C, G of a general 3R arm at every level, with and without grouping."""
    tab = DHTable([DHJoint("revolute", "sym", "sym", "sym", 0.0) for _ in range(3)], name="general 3R")
    base = make_chain(tab)
    pi_g, _ = group(base)
    grouped = make_chain(tab, pi_symbols=pi_g)
    out = {}
    for label, ch in (("no grouping", base), ("grouping", grouped)):
        for level in ("none", "semi"):
            out[f"{level}, {label}"] = _counts(derive(ch, level))
        eq = derive(ch, "semi")
        out[f"full, {label}"] = _counts(eq, lambda e: eq.alg.full(e, reduce=False))
        out[f"full sin²→1−cos², {label}"] = _counts(eq, lambda e: eq.alg.full(e, reduce=True))
    return out


REPORT = {"m3": (9, 103), "m6": (45, 640306), "3R": (409, 1229)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="machine-readable summary")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    m3 = point_mass_energy(3)
    m6 = point_mass_energy(6)
    eq3 = general_3r_equations()
    best_ld = eq3["none, grouping"]["total_H_all"]
    best_plain = eq3["full sin²→1−cos², no grouping"]["total_H_upper"]
    summary = {
        "m3_at_O3": {"report": {"ld": 9, "expanded": 103},
                     "ours": {"ld": m3["ld_form"], "expanded": m3["expanded_collected"]},
                     "detail": m3},
        "m6_at_O6": {"report": {"ld": 45, "expanded_before_collecting": 640306},
                     "ours": {"ld": m6["ld_form"], "expanded_before_collecting": m6["expanded_before_collecting"]},
                     "detail": m6},
        "general_3R_equations": {"report": {"ld_and_grouping": 409, "neither": 1229},
                                 "ours_closest": {"ld_and_grouping (level none, H both triangles)": best_ld,
                                                  "neither (full, sin²→1−cos², H upper)": best_plain},
                                 "all_conventions": eq3},
        "seconds": time.perf_counter() - t0,
    }
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        print()
        return 0
    w = sys.stdout.write
    w("LD term counts vs the report (MODISA-4 §2.3, docs/method.md §4)\n\n")
    w(f"{'claim':58s} {'ours':>10s} {'report':>10s}\n")
    w(f"{'KE of m3 at O3 (general 6R), LD form':58s} {m3['ld_form']:>10d} {9:>10d}\n")
    w(f"{'KE of m3 at O3, expanded and collected':58s} {m3['expanded_collected']:>10d} {103:>10d}\n")
    w(f"{'KE of m6 at O6, LD form':58s} {m6['ld_form']:>10d} {45:>10d}\n")
    w(f"{'KE of m6 at O6, expanded before collecting':58s} {m6['expanded_before_collecting']:>10,d} {640306:>10,d}\n")
    w(f"{'general 3R equations, LD + grouping':58s} {best_ld:>10d} {409:>10d}\n")
    w(f"{'general 3R equations, neither':58s} {best_plain:>10d} {1229:>10d}\n\n")
    w("Conventions.  LD form: LD terms and duals (X0456) are single symbols, q̇iq̇j one factor:\n"
      "each of the N_pairs·3 products u_i·u_j of the LD-form ½m v·v is one term (3 pairs → 9,\n"
      "15 pairs → 45).  m3 expanded: cosines and sines of θ and α multiplied out and collected,\n"
      f"sin² kept (as appendix 2's listing); with sin² → 1 − cos² it would be "
      f"{m3['expanded_collected_sin2_reduced']}.  m6 'before collecting': Σ over the 45 LD-form\n"
      "terms of (terms of factor 1 expanded) × (terms of factor 2 expanded), as the report did.\n\n")
    w("General 3R (every α, a, S symbolic, gravity G0X, G0Y, G0Z symbolic), totals of H, C, G:\n")
    w(f"  {'level, grouping':40s} {'H upper':>8s} {'C':>6s} {'G':>5s} {'H∪C∪G':>7s} {'H all':>7s}\n")
    for k, v in eq3.items():
        w(f"  {k:40s} {v['H_upper']:>8d} {v['C']:>6d} {v['G']:>5d} {v['total_H_upper']:>7d} {v['total_H_all']:>7d}\n")
    w("\nThe report does not state how it counted the 3R equations (which H entries, which\n"
      "trigonometric rules REDUCE applied, how gravity was entered); no convention above gives\n"
      "exactly 409 and 1,229.  The closest are LD + grouping at level 'none' counted over all\n"
      f"H entries ({best_ld}, report 409, −{409 - best_ld}) and no LD, no grouping at level full with\n"
      f"sin² → 1 − cos² over the upper triangle ({best_plain}, report 1,229); the ratio\n"
      f"{best_plain / best_ld:.2f} vs the report's {1229 / 409:.2f}: the same 'about three times' saving.\n")
    w(f"\n({summary['seconds']:.1f} s)\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
