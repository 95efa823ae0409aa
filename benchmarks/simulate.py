#!/usr/bin/env python
"""Wall time of a 5 s PD simulation (targets: ≤ 1 s for the 3-link ODTÜ-ASELSAN,
≤ 3 s for the 7-DOF panda arm). LSODA, rtol 1e-6, atol 1e-8, joint limits watched.
Issue 14 target: a 5 s ODTÜ-ASELSAN run with friction (Coulomb stick phase, viscous, offset),
armature and the DC-motor voltage drive ≤ 1 s (constant voltages, and a PD loop in volts); the
ratio to the plain ODTÜ PD run is printed.

Prints, per robot: median wall time over ``--repeat`` runs, right-hand-side evaluations,
time per evaluation, and PASS/FAIL against the target. ``--json`` for machine output.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import warnings

import numpy as np

from linearity.model.actuators import from_tables
from linearity.model.robot import load_robot
from linearity.simulation import PD, ConstantInput, simulate

CASES = [
    # name, steps (deg), Kp (N·m/rad), Kv (N·m·s/rad), target (s)
    ("odtu_aselsan", [30, 45, 60], [10] * 3, [1] * 3, 1.0),
    ("panda", [30, 30, 30, -60, 30, 60, 30], [100] * 7, [10] * 7, 3.0),
]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--method", default="LSODA")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for name, steps, kp, kv, target in CASES:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            robot = load_robot(name)
        ctrl = PD(kp, kv, robot.n)
        times, res = [], None
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            res = simulate(robot, ctrl, np.radians(steps), t_final=5.0, method=args.method)
            times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        rows.append({"robot": name, "n": robot.n, "wall_s": med, "min_s": min(times),
                     "nfev": res.solver["nfev"], "us_per_eval": 1e6 * med / max(res.solver["nfev"], 1),
                     "PI": res.PI, "target_s": target, "pass": med <= target})
    # friction + armature + voltage drive, constant voltages (the report's experiment)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("odtu_aselsan")
    robot.actuators = from_tables(robot.joint_names, {
        jn: {"gear_ratio": 100.0, "rotor_inertia": 5e-6, "viscous": 0.5, "coulomb": c, "offset": 0.05,
             "kt": 0.05, "ke": 0.05, "resistance": 2.0} for jn, c in zip(robot.joint_names, (1.0, 2.0, 3.0))})
    ref = rows[0]["wall_s"]
    for label, ctrl, steps, q0 in (
            ("odtu friction+voltage, constant V", ConstantInput([1.5, 0.53, 1.1]), np.zeros(3), [0.1, -1.47, -3.83]),
            ("odtu friction+voltage, PD in volts", PD([20.0] * 3, [2.0] * 3, 3), np.radians([30, 45, 60]), None)):
        times, res = [], None
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            res = simulate(robot, ctrl, steps, t_final=5.0, method=args.method, drive="voltage", q0=q0)
            times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        rows.append({"robot": label, "n": 3, "wall_s": med, "min_s": min(times),
                     "nfev": res.solver["nfev"], "us_per_eval": 1e6 * med / max(res.solver["nfev"], 1),
                     "PI": res.PI, "target_s": 1.0, "pass": med <= 1.0, "ratio_to_plain_odtu": med / ref,
                     "mode_changes": res.solver["mode_changes"]})
    if args.json:
        json.dump(rows, sys.stdout, indent=2)
        print()
    else:
        print(f"5 s PD simulation, {args.method}, rtol 1e-6, atol 1e-8, median of {args.repeat}")
        for r in rows:
            print(f"  {r['robot']:<34} N={r['n']}  {r['wall_s'] * 1e3:8.1f} ms  (min {r['min_s'] * 1e3:.1f} ms, "
                  f"{r['nfev']} evaluations, {r['us_per_eval']:.1f} µs/evaluation incl. output)  "
                  f"target ≤ {r['target_s']:g} s: {'PASS' if r['pass'] else 'FAIL'}"
                  + (f"  ({r['ratio_to_plain_odtu']:.2f}x the plain ODTÜ run, {r['mode_changes']} "
                     "stick/slip mode changes)" if "ratio_to_plain_odtu" in r else ""))
    return 0 if all(r["pass"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
