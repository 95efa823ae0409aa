"""ODTÜ-ASELSAN robot, first three links (report Table 3.1, appendix 4, chapter 5): H, C, G
entries, LE over the report's region, the conditions for LE = 0 (eq. 2.50) and the linear
equations (eq. 2.51), and the rail-and-slider attachment study (two symmetric sliders of up to
5 kg each on rails along links 2 and 3; geometry in studies/designs/odtu_aselsan_attachment.toml).

Run: ``python studies/odtu_aselsan.py [--out DIR] [--json]``.
"""
from __future__ import annotations

import copy
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _design_util as U  # noqa: E402

G0 = 9.81


def report_entries(q):
    """The report's printed entries (docs/method.md §5.7) at q (SI)."""
    s2, c2, s3, c3 = np.sin(q[1]), np.cos(q[1]), np.sin(q[2]), np.cos(q[2])
    c23 = -0.00146342 * s3 + 0.0308466 * c3
    return {"H22": 0.44505949 + 0.00146342 * c3 + 0.03084660 * s3,
            "H23": 0.0458097 + 0.000731712 * c3 + 0.0154233 * s3,
            "H33": 0.0458097,
            "C[2,(2,3)]": c23, "C[2,(3,3)]": c23 / 2, "C[3,(2,2)]": -c23 / 2, "C[1,(1,1)]": 0.0,
            "G1": 0.0,
            "G2": G0 * (0.00243904 * s2 * s3 - 0.0514110 * s2 * c3 + 0.00233658 * s2 - 0.0514110 * s3 * c2
                        - 0.00243904 * c2 * c3 - 0.815265665 * c2)}


def ours(dyn, q):
    H, C, G = dyn.H(q), dyn.C(q), dyn.G(q)
    # C columns: pairs (1,1),(1,2),(1,3),(2,2),(2,3),(3,3)
    return {"H22": H[1, 1], "H23": H[1, 2], "H33": H[2, 2], "C[2,(2,3)]": C[1, 4], "C[2,(3,3)]": C[1, 5],
            "C[3,(2,2)]": C[2, 3], "C[1,(1,1)]": C[0, 0], "G1": G[0], "G2": G[1]}


def main() -> int:
    args = U.parse_args("odtu_aselsan", __doc__)
    out = Path(args.out)
    import matplotlib

    from linearity.design import load_design
    from linearity.dynamics import build_dynamics
    from linearity.index.conditions import constant_equations, linear_conditions
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robot = U.quiet_load("odtu_aselsan")
    spec = load_design(U.DESIGNS / "odtu_aselsan_attachment.toml")
    ix = U.design_index(spec, robot)
    dyn = build_dynamics(robot)
    # ---- H, C, G entries at a few configurations
    rng = np.random.default_rng(1)
    rows, worst = [], 0.0
    for q in [np.array([0.3, -0.7, 0.4]), rng.uniform(-2, 2, 3)]:
        rep_e, our_e = report_entries(q), ours(dyn, q)
        for k in rep_e:
            d = our_e[k] - rep_e[k]
            worst = max(worst, abs(d))
            rows.append([k, np.array2string(q, precision=3), rep_e[k], our_e[k], d])
    le0 = ix.value()
    contrib0 = ix.contributions()
    # ---- conditions (2.50) and linear equations (2.51)
    cond = linear_conditions(ix, free_links=[2, 3])
    eqs = constant_equations(ix, cond)
    p = robot.pi.reshape(3, 10)
    a23 = 0.3
    m2_needed = -a23 * p[2, 9] / (p[1, 6] / p[1, 9])
    # ---- the attachment design
    res, rep = U.run_design(spec, robot=robot, index=ix)
    figs = U.design_figures(rep, out, "attachment")
    # ---- budget sweep: LE vs total added mass (sliders up to 5 kg each, then unlimited)
    budgets = [0.5, 1, 2, 3, 4, 6, 8, 10, 12, 14, 16, 18, 20]
    sweep = []
    for B in budgets:
        s = copy.deepcopy(spec)
        s.total_added_mass = (0.0, B)
        s.multistart = 6
        r_, _ = U.run_design(s, robot=robot, index=ix)
        sweep.append({"budget": B, "LE": r_.le_after, "added": sum(b["mass_total"] for b in r_.bodies()),
                      "bodies": [(b["name"], b["mass_each"], b["position"][0]) for b in r_.bodies()]})
    # without the 5 kg limit per slider: the least LE the rails can give, and the mass it takes
    s = copy.deepcopy(spec)
    for b in s.bodies:
        b.mass = (0.0, 50.0)
    s.total_added_mass = None
    s.multistart = 12
    res_inf, rep_inf = U.run_design(s, robot=robot, index=ix)
    added_inf = sum(b["mass_total"] for b in rep_inf["bodies"])
    ca_ = rep["contributions_after"]
    labels = [(f"H{i + 1}{j + 1}", ca_["H"][i][j]) for i in range(3) for j in range(3)]
    prs = [(i, j) for i in range(3) for j in range(i, 3)]
    labels += [(f"C{r + 1},({i + 1},{j + 1})", ca_["C"][r][c]) for r in range(3) for c, (i, j) in enumerate(prs)]
    labels += [(f"G{i + 1}", ca_["G"][i]) for i in range(3)]
    top = sorted(labels, key=lambda t: -t[1])[:4]
    # ---- free counterweights (4 point masses in boxes): the least added mass for LE = 0
    cw = load_design(U.DESIGNS / "odtu_aselsan_counterweights.toml")
    res_cw, rep_cw = U.run_design(cw, robot=robot, index=ix)
    zero = 1e-8 * le0
    lo, hi = 0.0, cw.total_added_mass[1]
    hit = res_cw if res_cw.le_after <= zero else None
    while hit is not None and hi - lo > 0.05:
        mid = 0.5 * (lo + hi)
        s = copy.deepcopy(cw)
        s.total_added_mass = (0.0, mid)
        r_, _ = U.run_design(s, robot=robot, index=ix)
        if r_.le_after <= zero:
            hi, hit = mid, r_
        else:
            lo = mid
    cw_zero = None
    if hit is not None:
        cw_zero = {"budget_kg": hi, "below_kg": lo, "LE": hit.le_after,
                   "bodies": [(b["name"], b["mass_each"], b["position"]) for b in hit.bodies()]}
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.plot([0] + [w["budget"] for w in sweep], [le0] + [w["LE"] for w in sweep], "o-", label="sliders ≤ 5 kg each")
    ax.axhline(res_inf.le_after, color="gray", ls="--", label=f"sliders ≤ 50 kg each, no budget: {res_inf.le_after:.3g} "
                                                             f"at {added_inf:.3g} kg")
    ax.set_xlabel("total added mass budget (kg)")
    ax.set_ylabel("LE")
    ax.set_yscale("log")
    ax.set_title("ODTÜ-ASELSAN attachment: LE vs added mass")
    ax.legend()
    figs.append(U.savefig(fig, out / "attachment_budget_sweep.png"))
    summary = {"entries": [{"entry": r[0], "q": r[1], "report": r[2], "ours": r[3]} for r in rows],
               "entries_max_abs_diff": worst, "LE": le0, "region": ix.region.tolist(),
               "contributions_totals": {k: float(np.sum(v)) for k, v in contrib0.items()},
               "conditions_2_50": cond.equations, "linear_equations_2_51": eqs,
               "m2_for_LE0_kg": m2_needed,
               "attachment": U.design_summary(res, rep),
               "budget_sweep": sweep,
               "largest_remaining_contributions": top,
               "free_counterweights": U.design_summary(res_cw, rep_cw) | {"LE_zero": cw_zero},
               "unlimited_sliders": U.design_summary(res_inf, rep_inf) | {"added_mass": added_inf},
               "figures": figs}
    text = "\n".join([
        "ODTÜ-ASELSAN robot, first three links (report Table 3.1)",
        "", "H, C, G entries: report (docs/method.md §5.7) vs this model",
        U.table(["entry", "q", "report", "ours", "difference"], rows),
        f"  max |difference| {worst:.2e} (the report prints 6–9 digits)",
        "", f"LE over θ1 ∈ [0, 2π], θ2 ∈ [−π/2, π/4], θ3 ∈ [−5π/4, π/4]: {le0:.8g} "
            f"(H {np.sum(contrib0['H']):.4g}, C {np.sum(contrib0['C']):.4g}, G {np.sum(contrib0['G']):.4g}); "
            "the report prints no value",
        "", "conditions for LE = 0 with links 2, 3 free (report eq. 2.50: y2 = XY2 = YZ2 = 0, XZ2 = a23 m3 z3, "
            "XX2 = a23² m3 + YY2, m2 = −a23 m3/x2, x3 = y3 = XY3 = XZ3 = YZ3 = 0, XX3 = YY3):",
        *[f"  {e}" for e in cond.equations],
        f"  m2 = −a23 m3 / x2 = {m2_needed:.4g} kg (report ≈ 24.66 kg; the real link 2 has 4.327 kg)",
        "", "linear equations of motion under these conditions (report eq. 2.51: τ1 = const θ''1, "
            "τ2 = (m3a23² + ZZ2 + ZZ3)θ''2 + ZZ3θ''3, τ3 = ZZ3(θ''2 + θ''3)):", *[f"  {e}" for e in eqs],
        "", U.design_text("attachment (two 0–5 kg sliders per rail pair on links 2 and 3, ≤ 20 kg total)", res, rep),
        "", "budget sweep (total added mass ≤ B):",
        U.table(["budget (kg)", "LE", "added (kg)", "reduction %"],
                [[w["budget"], w["LE"], w["added"], 100 * (1 - w["LE"] / le0)] for w in sweep]),
        "  largest remaining contributions at the attachment optimum: "
        + ", ".join(f"{k} {v:.4g}" for k, v in top),
        f"  with sliders of up to 50 kg each and no budget: LE = {res_inf.le_after:.6g} "
        f"({res_inf.reduction_pct:.2f} % reduction) with {added_inf:.4g} kg added "
        f"({'; '.join(rep_inf['active_constraints']) or 'no bound active'}): LE = 0 is out of reach for "
        "sliders on these rails, which cannot cancel the off-axis terms (MY2, MY3, XY, YZ …) of eq. 2.50",
        "", U.design_text("free counterweights (two point masses on each of links 2, 3, in boxes, ≤ 20 kg)",
                          res_cw, rep_cw),
        (f"  least total added mass that makes LE = 0 (LE ≤ 1e-8·LE_before, bisection to 0.05 kg): "
         f"{cw_zero['budget_kg']:.4g} kg (LE = {cw_zero['LE']:.2g}; {cw_zero['below_kg']:.4g} kg is not enough)"
         if cw_zero else "  LE = 0 is not reached within the 20 kg budget"),
        f"figures: {', '.join(figs)}"])
    U.emit(args, summary, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
