"""PUMA 560, first three links (wrist joints locked, as in the 1996 journal version): LE over
the joint limits and the best counterweight design under a mass budget
(studies/designs/puma560_counterweights.toml), with a budget sweep.

Run: ``python studies/puma560.py [--out DIR] [--json]``.
"""
from __future__ import annotations

import copy
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _design_util as U  # noqa: E402


def main() -> int:
    args = U.parse_args("puma560", __doc__)
    out = Path(args.out)
    import matplotlib

    from linearity.design import load_design
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    spec = load_design(U.DESIGNS / "puma560_counterweights.toml")
    robot = U.quiet_load("puma560", lock=spec.lock)
    ix = U.design_index(spec, robot)
    c = ix.contributions()
    res, rep = U.run_design(spec, robot=robot, index=ix)
    figs = U.design_figures(rep, out, "puma560_counterweights")
    sweep = []
    for B in (1, 2, 5, 10, 20, 40):
        s = copy.deepcopy(spec)
        s.total_added_mass = (0.0, B)
        for b in s.bodies:
            b.mass = (0.0, B)
        r_, _ = U.run_design(s, robot=robot, index=ix, multistart=4)
        sweep.append({"budget": B, "LE": r_.le_after, "reduction_pct": r_.reduction_pct})
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.plot([0] + [w["budget"] for w in sweep], [res.le_before] + [w["LE"] for w in sweep], "o-")
    ax.set_xlabel("counterweight budget (kg)")
    ax.set_ylabel("LE")
    ax.set_title("PUMA 560 (links 1–3): LE vs counterweight mass")
    figs.append(U.savefig(fig, out / "puma560_budget_sweep.png"))
    summary = {"LE": ix.value(), "region": ix.region.tolist(),
               "contributions_totals": {k: float(v.sum()) for k, v in c.items()},
               "design": U.design_summary(res, rep), "budget_sweep": sweep, "figures": figs}
    text = "\n".join([
        "PUMA 560 (Armstrong, Khatib & Burdick 1986), joints 1–3, wrist locked; region = joint limits",
        f"LE = {ix.value():.8g} (H {c['H'].sum():.4g}, C {c['C'].sum():.4g}, G {c['G'].sum():.4g}); "
        "the journal's value is not in the project's sources",
        "", U.design_text("counterweights on links 2 and 3 (point masses in boxes, ≤ 10 kg)", res, rep),
        "", "budget sweep:", U.table(["budget (kg)", "LE", "reduction %"],
                                     [[w["budget"], w["LE"], w["reduction_pct"]] for w in sweep]),
        f"figures: {', '.join(figs)}"])
    U.emit(args, summary, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
