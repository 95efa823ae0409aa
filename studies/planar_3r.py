"""Planar 3R arm (report Fig. 2.3, eq. 2.41–2.49): the closed-form LE, the conditions for
LE = 0 and the linear equations that remain; the design that reaches LE = 0.

Run: ``python studies/planar_3r.py [--out DIR] [--json]``.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from linearity.testing.reference import planar_3r_le

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _design_util as U  # noqa: E402


def with_mxy(robot, m, x, y):
    """π with masses m and CoMs (x, y, 0) (inertia about the CoM kept)."""
    from linearity.model.params import LinkInertia, report_vector
    pi = robot.pi.reshape(3, 10).copy()
    for j in range(3):
        li = LinkInertia.from_report(pi[j])
        pi[j] = report_vector(m[j], np.array([x[j], y[j], 0.0]), li.inertia_com / li.mass * m[j])
    return pi.ravel()


def main() -> int:
    args = U.parse_args("planar_3r", __doc__)
    out = Path(args.out)
    from linearity import LinearityIndex, constant_equations, linear_conditions
    robot = U.quiet_load("planar_3r", gravity=[0.0, 0.0, -10.0])   # g = 10 in the plane of motion
    region = [[0, 2 * np.pi]] * 3
    ix = LinearityIndex(robot, region=region)
    a12, a23 = 0.4, 0.3
    # ---- eq. 2.41 at the model's parameters and at random ones
    rng = np.random.default_rng(0)
    rows, worst = [], 0.0
    p = robot.pi.reshape(3, 10)
    cases = [("model", p[:, 9], p[:, 6] / p[:, 9], p[:, 7] / p[:, 9])]
    for k in range(4):
        cases.append((f"random {k + 1}", rng.uniform(0.5, 5, 3), rng.uniform(-0.3, 0.4, 3), rng.uniform(-0.1, 0.1, 3)))
    for label, m, x, y in cases:
        le_exact = ix.value(with_mxy(robot, m, x, y))
        le_cf = planar_3r_le(a12, a23, m, x, y)
        worst = max(worst, abs(le_exact - le_cf) / le_cf)
        rows.append([label, le_cf, le_exact, le_exact - le_cf])
    # ---- conditions 2.44–2.46
    cond = linear_conditions(ix, free_links=[1, 2, 3])
    m1, x1, x2 = 3.0, -0.25, -0.2
    m2 = m1 * x1 * a23 / (a12 * (x2 - a23))
    m3 = -m1 * x1 * x2 / (a12 * (x2 - a23))
    pi_lin = with_mxy(robot, [m1, m2, m3], [x1, x2, 0.0], [0.0, 0.0, 0.0])
    le_at_conditions = ix.value(pi_lin)
    eqs = constant_equations(ix, cond, pi_lin)
    # ---- the design: everything free, LE -> 0
    res, rep = U.run_design(U.DESIGNS / "planar_3r_free.toml", robot=robot, index=ix)
    pa = res.pi_after.reshape(3, 10)
    ma, xa, ya = pa[:, 9], pa[:, 6] / pa[:, 9], pa[:, 7] / pa[:, 9]
    m2_rep = ma[0] * xa[0] * a23 / (a12 * (xa[1] - a23))
    m3_rep = -ma[0] * xa[0] * xa[1] / (a12 * (xa[1] - a23))
    figs = U.design_figures(rep, out, "planar_3r_design")
    summary = {"eq_2_41": {"cases": [{"case": r[0], "closed_form": r[1], "exact": r[2]} for r in rows],
                           "max_rel_error": worst},
               "conditions": cond.equations, "linearisable": cond.linearisable,
               "LE_at_report_conditions": le_at_conditions,
               "report_conditions": {"m1": m1, "x1": x1, "x2": x2, "m2": m2, "m3": m3},
               "constant_equations": eqs,
               "design": U.design_summary(res, rep) | {"m": ma.tolist(), "x": xa.tolist(), "y": ya.tolist(),
                                                       "m2_report_formula": m2_rep, "m3_report_formula": m3_rep},
               "figures": figs}
    text = "\n".join([
        "Planar 3R (report Fig. 2.3), g = 10, R = [0, 2π]³, unit weights",
        "", "eq. 2.41: report's closed form vs the exact Linearity Index",
        U.table(["case", "report eq. 2.41", "exact LE", "difference"], rows),
        f"  max relative difference {worst:.2e}",
        "", "conditions for LE = 0 (report eq. 2.44–2.46: y1 = y2 = x3 = y3 = 0, "
            "m2 = m1x1a23/(a12(x2−a23)), m3 = −m1x1x2/(a12(x2−a23))):",
        *[f"  {e}" for e in cond.equations],
        f"  report's conditions with m1 = {m1}, x1 = {x1}, x2 = {x2}: m2 = {m2:.6g}, m3 = {m3:.6g} kg -> "
        f"LE = {le_at_conditions:.3g} (report: 0)",
        "", "linear equations of motion that remain (report eq. 2.47–2.49):", *[f"  {e}" for e in eqs],
        "", U.design_text("design (all parameters free, m1 = 3 kg, m2, m3 in [1, 10] kg)", res, rep),
        f"  at the optimum: y = {np.array2string(ya, precision=3)}, x3 = {xa[2]:.2e}; "
        f"m2 = {ma[1]:.6g} (report formula {m2_rep:.6g}), m3 = {ma[2]:.6g} (report formula {m3_rep:.6g})",
        f"figures: {', '.join(figs)}"])
    U.emit(args, summary, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
