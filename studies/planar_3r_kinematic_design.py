"""Kinematic design of the planar 3R for linear dynamics (report eq. 2.40–2.49), through the
design module (``[[lengths]]``, docs/method.md §5.8).

On the shipped ``planar_3r`` model (its joint limits as the region, its gravity):

1. ``studies/designs/planar_3r_lengths.toml``: minimise LE over the link lengths a12, a23 in
   [0.1, 1.0] m, inertia fixed;
2. ``studies/designs/planar_3r_lengths_moments.toml``: the lengths and the first moments
   MX_j, MY_j of all links (masses fixed; the inertias free so that every link stays
   physically consistent), and the residuals of the LE = 0 conditions (eq. 2.47–2.49):
   y_j = 0, x3 = 0, m2 = m1 x1 a23 / (a12 (x2 − a23)), m3 = −m1 x1 x2 / (a12 (x2 − a23)).

The figures of the earlier version of this study (the LD engine's symbolic lengths,
:class:`linearity.dynamics.ld.index_symbolic.KinematicLE`, no physical-consistency constraint) are
printed next to them; ``--ld`` recomputes them (slow: the symbolic derivation).

Run: ``python studies/planar_3r_kinematic_design.py [--json] [--ld]``.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

from linearity.design import optimize

DESIGNS = Path(__file__).resolve().parent / "designs"
#: the LD study's figures (KinematicLE + IPOPT, bounds [0.1, 1.0] m)
PREVIOUS = {"lengths_only": {"LE": 55.9154, "A12": 0.1000, "A23": 0.1000},
            "lengths_and_first_moments": {"LE": 1.3674e-27, "A12": 0.2349, "A23": 0.4134}}


def _ld(robot) -> dict:
    """The LD engine's minimisations (the earlier study), for comparison."""
    from linearity.dynamics.ld.dh import dh_params_from_robot, table_from_robot
    from linearity.dynamics.ld.index_symbolic import KinematicLE
    tab = table_from_robot(robot)
    pi = dh_params_from_robot(robot, tab)
    kle = KinematicLE(tab, [(2, "a"), (3, "a")], region=robot.limits(), gravity_B0=tab.base_R.T @ robot.gravity)
    r1 = kle.minimize([0.4, 0.3], pi, [(0.1, 1.0), (0.1, 1.0)])
    free = {f"{p}{j}": (-2.0, 2.0) for j in (1, 2, 3) for p in ("MX", "MY")}
    r2 = kle.minimize([0.4, 0.3], pi, [(0.1, 1.0), (0.1, 1.0)], free_pi=free)
    return {"lengths_only": {"LE": r1["LE"], **r1["kappa"]},
            "lengths_and_first_moments": {"LE": r2["LE"], **r2["kappa"]}}


def _step(file: str) -> dict:
    run = optimize(DESIGNS / file)
    lens = {r["name"]: r["length_after"] for r in run.report["lengths"]}
    return {"file": file, "LE_before": run.le_before, "LE": run.le_after, "A12": lens["a12"], "A23": lens["a23"],
            "status": run.status, "spread": run.spread, "pi_after": run.pi_after, "seconds": run.time_s}


def _residuals(step: dict) -> dict:
    p = step["pi_after"].reshape(3, 10)
    m = p[:, 9]
    x, y = p[:, 6] / m, p[:, 7] / m
    a12, a23 = step["A12"], step["A23"]
    return {"y1": y[0], "y2": y[1], "x3": x[2], "y3": y[2],
            "m2 - m1 x1 a23/(a12(x2-a23))": m[1] - m[0] * x[0] * a23 / (a12 * (x[1] - a23)),
            "m3 + m1 x1 x2/(a12(x2-a23))": m[2] + m[0] * x[0] * x[1] / (a12 * (x[1] - a23))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--ld", action="store_true", help="recompute the LD engine's figures (slow)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    s1 = _step("planar_3r_lengths.toml")
    s2 = _step("planar_3r_lengths_moments.toml")
    cond = _residuals(s2)
    prev = PREVIOUS
    if args.ld:
        from linearity import load_robot
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            prev = _ld(load_robot("planar_3r"))
    out = {"model": "planar_3r", "LE_model": s1["LE_before"],
           "lengths_only": {k: v for k, v in s1.items() if k != "pi_after"},
           "lengths_and_first_moments": {k: (v.tolist() if k == "pi_after" else v) for k, v in s2.items()},
           "eq_2_47_49_residuals": cond, "previous_LD": prev, "seconds": time.perf_counter() - t0}
    if args.json:
        json.dump(out, sys.stdout, indent=2, default=float)
        print()
        return 0
    print("planar 3R: link lengths as design variables (linearity.design, [[lengths]])")
    print(f"  model lengths a12 = 0.4 m, a23 = 0.3 m: LE = {s1['LE_before']:.10g}")
    for lab, s, key in (("1. lengths only", s1, "lengths_only"),
                        ("2. lengths + MX_j, MY_j (+ inertia, masses fixed)", s2, "lengths_and_first_moments")):
        p = prev[key]
        print(f"  {lab}: IPOPT {s['status']}: LE {s['LE_before']:.6g} -> {s['LE']:.6g} at a12 = {s['A12']:.4f}, "
              f"a23 = {s['A23']:.4f}   (LD study: LE {p['LE']:.6g} at a12 = {p['A12']:.4f}, a23 = {p['A23']:.4f})")
    print("     residuals of the LE = 0 conditions (eq. 2.47-2.49): "
          + ", ".join(f"{k}: {v:.2e}" for k, v in cond.items()))
    print("     (the LE = 0 set is a family: the lengths of step 2 need not match the LD study's)")
    print(f"  ({out['seconds']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
