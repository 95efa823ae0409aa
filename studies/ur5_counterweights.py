"""UR5 (example-robot-data): counterweights under a mass budget — twelve 5 cm box masses (two
per link), each with free mass and position near its joint, 5 kg in total (48 variables;
studies/designs/ur5_counterweights.toml).  Also the 40–70-variable benchmark case.

Run: ``python studies/ur5_counterweights.py [--out DIR] [--json]``.
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _design_util as U  # noqa: E402


def main() -> int:
    args = U.parse_args("ur5_counterweights", __doc__)
    out = Path(args.out)
    from linearity.design import load_design
    spec = load_design(U.DESIGNS / "ur5_counterweights.toml")
    robot = U.quiet_load("ur5", lock=spec.lock)
    ix = U.design_index(spec, robot)
    c = ix.contributions()
    res, rep = U.run_design(spec, robot=robot, index=ix)
    figs = U.design_figures(rep, out, "ur5_counterweights")
    used = [b for b in rep["bodies"] if b["mass_each"] > 1e-6]
    summary = {"LE": ix.value(), "contributions_totals": {k: float(v.sum()) for k, v in c.items()},
               "n_variables": res.problem.n_vars, "design": U.design_summary(res, rep), "figures": figs}
    text = "\n".join([
        f"UR5, 6 joints, region = joint limits: LE = {ix.value():.8g} "
        f"(H {c['H'].sum():.4g}, C {c['C'].sum():.4g}, G {c['G'].sum():.4g})",
        "", U.design_text(f"12 box counterweights, {res.problem.n_vars} variables, ≤ 5 kg in total", res, rep),
        f"  {len(used)} of 12 bodies carry mass; total added {sum(b['mass_total'] for b in used):.4g} kg",
        f"figures: {', '.join(figs)}"])
    U.emit(args, summary, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
