"""The report's size claims for the Lipkin-Duffy notation (docs/method.md §4, report §2.3), reproduced.

1. Kinetic energy of a point mass m3 at O_3 of a general 6R arm (only the ½ m v·v part,
   every kinematic dimension symbolic): terms in LD form vs fully expanded (report: 9 vs 103).
2. The same for m6 at O_6: LD form vs expanded *before collecting* (report: 45 vs 640,306; the
   report got the second number from the term counts of the LD elements, without expanding:
   the product of the expanded sizes of the two LD factors of every LD-form term, summed).
3. All equations (H, C, G) of a general 3R arm with no numeric dimension: LD + grouping vs
   neither (report: 409 vs 1,229), under several counting conventions.

The counters and their convention are in :mod:`linearity.dynamics.ld.counts`; the report's numbers in
:mod:`linearity.testing.reference`.

Run: ``python studies/ld_term_counts.py [--json]``.
"""
from __future__ import annotations

import argparse
import json
import sys
import time

from linearity.dynamics.ld.counts import general_3r_equations, point_mass_energy
from linearity.testing.reference import LD_TERM_COUNTS

REPORT = {"m3": LD_TERM_COUNTS["m3_at_O3"], "m6": LD_TERM_COUNTS["m6_at_O6"], "3R": LD_TERM_COUNTS["general_3R"]}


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
        "m3_at_O3": {"report": {"ld": REPORT["m3"][0], "expanded": REPORT["m3"][1]},
                     "ours": {"ld": m3["ld_form"], "expanded": m3["expanded_collected"]},
                     "detail": m3},
        "m6_at_O6": {"report": {"ld": REPORT["m6"][0], "expanded_before_collecting": REPORT["m6"][1]},
                     "ours": {"ld": m6["ld_form"], "expanded_before_collecting": m6["expanded_before_collecting"]},
                     "detail": m6},
        "general_3R_equations": {"report": {"ld_and_grouping": REPORT["3R"][0], "neither": REPORT["3R"][1]},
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
    w(f"{'KE of m3 at O3 (general 6R), LD form':58s} {m3['ld_form']:>10d} {REPORT['m3'][0]:>10d}\n")
    w(f"{'KE of m3 at O3, expanded and collected':58s} {m3['expanded_collected']:>10d} {REPORT['m3'][1]:>10d}\n")
    w(f"{'KE of m6 at O6, LD form':58s} {m6['ld_form']:>10d} {REPORT['m6'][0]:>10d}\n")
    w(f"{'KE of m6 at O6, expanded before collecting':58s} {m6['expanded_before_collecting']:>10,d} {REPORT['m6'][1]:>10,d}\n")
    w(f"{'general 3R equations, LD + grouping':58s} {best_ld:>10d} {REPORT['3R'][0]:>10d}\n")
    w(f"{'general 3R equations, neither':58s} {best_plain:>10d} {REPORT['3R'][1]:>10d}\n\n")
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
