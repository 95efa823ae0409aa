"""Kinematic design of the planar 3R for linear dynamics (report eq. 2.40–2.49).

With the link lengths a12, a23 left symbolic, the LD derivation gives H, C, G and hence the
Linearity Index as an exact polynomial LE(a12, a23, π) (:class:`linearity.dynamics.ld.index_symbolic.KinematicLE`).
This study, on the shipped ``planar_3r`` model (its joint limits as the region, its gravity):

1. checks LE at the model's own lengths against the exact index (``linearity.index.le``);
2. minimises LE over (a12, a23) within bounds, inertia fixed (IPOPT);
3. minimises LE over (a12, a23) and the first moments MX_j, MY_j of all links (masses fixed:
   counterweighting), and checks the optimum against the LE = 0 conditions (eq. 2.47–2.49):
   y_j = 0, x3 = 0, m2 = m1 x1 a23 / (a12 (x2 − a23)), m3 = −m1 x1 x2 / (a12 (x2 − a23)).
   (Physical consistency of the changed links is not imposed here; ``linearity.design`` does that
   for inertial designs.)

Run: ``python studies/planar_3r_kinematic_design.py [--json] [--bounds 0.1,1.0]``.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
import warnings

from linearity import load_robot
from linearity.dynamics.ld.dh import dh_params_from_robot, table_from_robot
from linearity.dynamics.ld.index_symbolic import KinematicLE
from linearity.model.robot import parse_list


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--bounds", default="0.1,1.0", help="bounds of a12 and a23, m (default 0.1,1.0)")
    args = ap.parse_args(argv)
    lo, hi = parse_list(args.bounds, "--bounds", 2)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("planar_3r")
    tab = table_from_robot(robot)
    pi = dh_params_from_robot(robot, tab)
    kle = KinematicLE(tab, [(2, "a"), (3, "a")], region=robot.limits(),
                      gravity_B0=tab.base_R.T @ robot.gravity)
    a0 = [float(tab.joints[1].a), float(tab.joints[2].a)]
    le_model = kle.value(a0, pi)
    try:
        from linearity import LinearityIndex
        le_lead = LinearityIndex(robot).value()
    except ImportError:  # pragma: no cover
        le_lead = None
    r_len = kle.minimize(a0, pi, [(lo, hi), (lo, hi)])
    m2, m3 = pi[19], pi[29]
    free = {f"{p}{j}": (-2.0, 2.0) for j in (1, 2, 3) for p in ("MX", "MY")}
    r_all = kle.minimize(a0, pi, [(lo, hi), (lo, hi)], free_pi=free)
    f = r_all["pi_free"]
    a12, a23 = r_all["kappa"]["A12"], r_all["kappa"]["A23"]
    m1 = pi[9]
    x1, x2 = f["MX1"] / m1, f["MX2"] / m2
    cond = {"y1": f["MY1"] / m1, "y2": f["MY2"] / m2, "x3": f["MX3"] / m3, "y3": f["MY3"] / m3,
            "m2 - m1 x1 a23/(a12(x2-a23))": m2 - m1 * x1 * a23 / (a12 * (x2 - a23)),
            "m3 + m1 x1 x2/(a12(x2-a23))": m3 + m1 * x1 * x2 / (a12 * (x2 - a23))}
    out = {
        "model": "planar_3r", "region": robot.limits().tolist(), "gravity": robot.gravity.tolist(),
        "lengths_model": {"A12": a0[0], "A23": a0[1]},
        "LE_model": le_model, "LE_model_lead_index": le_lead,
        "lengths_only": {k: r_len[k] for k in ("status", "LE0", "LE", "kappa")},
        "lengths_and_first_moments": {k: r_all[k] for k in ("status", "LE0", "LE", "kappa", "pi_free")},
        "eq_2_47_49_residuals": cond,
        "model_masses": {"M2": m2, "M3": m3, "MX2": pi[16], "MX3": pi[26]},
        "seconds": time.perf_counter() - t0,
    }
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
        return 0
    print("planar 3R: Linearity Index as a function of the link lengths (LD, symbolic a12, a23)")
    print(f"  model lengths a12 = {a0[0]:.4f} m, a23 = {a0[1]:.4f} m: LE = {le_model:.10g}"
          + (f"  (linearity.index.le: {le_lead:.10g})" if le_lead is not None else ""))
    print(f"  1. lengths only, bounds [{lo:g}, {hi:g}] m: IPOPT {r_len['status']}: "
          f"LE {r_len['LE0']:.6g} -> {r_len['LE']:.6g} at a12 = {r_len['kappa']['A12']:.4f}, "
          f"a23 = {r_len['kappa']['A23']:.4f}")
    pf = r_all["pi_free"]
    print(f"  2. lengths + MX_j, MY_j (masses fixed): IPOPT {r_all['status']}: LE {r_all['LE0']:.6g} -> "
          f"{r_all['LE']:.6g} at a12 = {r_all['kappa']['A12']:.4f}, a23 = {r_all['kappa']['A23']:.4f}, "
          + ", ".join(f"{k} = {v:.4f}" for k, v in pf.items()))
    print("     residuals of the LE = 0 conditions (eq. 2.47-2.49): "
          + ", ".join(f"{k}: {v:.2e}" for k, v in cond.items()))
    print(f"  ({out['seconds']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
